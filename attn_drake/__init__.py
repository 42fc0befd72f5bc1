"""attn-drake: the attentional HRI manipulation architecture of Broquere et al. (2014), Drake-free core."""
