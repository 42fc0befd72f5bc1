"""Benchmarks: `attn-drake bench loop` (`loop`, the closed loop's ratios in one process),
`attn-drake bench planning` (`planning`, the planners on the workcell's layouts), `attn-drake
bench trrt` (`trrt`, T-RRT on a 7-D toy problem) and the micro-benches, one module each
(`python -m attn_drake.sims.bench.<name>`), all timed with `attn_drake.sims.bench.timing`
(best of N, wall and process CPU time)."""
