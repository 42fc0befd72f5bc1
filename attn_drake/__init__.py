"""attn-drake: the attentional HRI manipulation architecture (Broquere et al. 2014), pure core."""
