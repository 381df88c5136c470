# @package _global_
# Forced double-well Duffing oscillator with a linear, unforced model, tracking sin t − 1.
defaults:
  - plant_base
  - override /plant: duffing
  - _self_
tags: [plants, duffing]
