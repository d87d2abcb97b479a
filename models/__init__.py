"""The Mini Cheetah model file and its generator (shipped as package data:
`drake_ballbot.models`)."""
