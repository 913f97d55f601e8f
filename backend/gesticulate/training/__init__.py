"""Training of the diffusion generator (torch): data sets, window sampling, the (DDP) train loop."""
