# Attentional system and executive parameters (paper Table 1, Section 3.1.1).
# Schema: attn_drake.params.AttentionParams. Values marked "ours" are not given by the paper.
dt: 0.01
p_min: 1
p_max: 10
proximity: [0.1, 1.0]
interaction: [1.0, 3.0]
far: [3.0, 5.0]
v_max: 3.0
robot_max_speed: 2.0
k_visibility: 0.5
k_reachability: 0.5
place_target: basket
search:
  period: 10
track:
  beta: 4.5
  gamma: 0.33
  delta: -11.5
avoid:
  beta: 2.01
  gamma: 1.08
  delta: 0.33
  lam: 1.67
  pelvis_stop_distance: 0.1  # eq. (13) as printed: sigma[1], pelvis distance
  # ours, after ISO/TS 15066 speed-and-separation monitoring (protective stop): stop while
  # sigma[2], the minimal robot-human body distance, is below stop_distance; resume only once
  # it exceeds resume_distance (hysteresis). Over every body part; the only exemption is the
  # target hand of the executing handover within handover_radius of the tool (ours).
  stop_distance: 0.2
  resume_distance: 0.3
  closing_speed: 0.05   # ours, m/s: the stop needs the body distance closing this fast ...
  contact_distance: 0.05  # ours, m: ... except below this, always
  handover_radius: 0.5  # ours, m
  grab_speed: 0.5       # ours, m/s: the exempt hand moving at the tool faster stops the arm
  yield_speed: 0.15     # ours, m/s: ... and faster than this within yield_radius of it
  yield_radius: 0.15    # ours, m
pick:
  d_max: 0.7
  d_release: 3.0
place:
  d_max: 0.7
  d_release: 3.0
give:
  beta: 0.8
  gamma: 0.5      # ours
  d_max: 1.5      # ours: robot reach + human arm reach
receive:
  beta: 0.75
  gamma: 0.5      # ours
  d_max: 1.5      # ours: robot reach + human arm reach
executive:
  k_new_old: 3
  repeat_cycles: 3          # ours
  d_go_held: 0.03           # ours (<= the Holder's grasp_tolerance)
  grasp_timeout_s: 2.0      # ours
  open_time_s: 0.5          # ours
  handover_timeout_s: 10.0  # ours
  retry_delay_s: 1.0        # ours: IDLE pause after a failed task
  lift_offset: [0.0, 0.0, 0.15]
  retreat_offset: [0.2, 0.0, 0.05]  # ours: after a handover, back from the hand (see executive)
  fresh_offer_s: 0.5        # ours: a spent handover hand counts again once withdrawn this long
  stall_timeout_s: 20.0     # ours: a task without progress this long is given up (fallback)
  release_grace_s: 0.3      # ours: a first sub-step's dominant may flicker unreleased this long
  progress_tau_s: 0.5       # ours: progress = tau advanced this much since the last progress
  max_plan_failures: 3      # ours: ... or whose plans failed this many times in a row
  give_up_retry_s: 10.0     # ours: the pause after a give-up before a task starts again
