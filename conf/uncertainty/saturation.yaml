# Actuator saturation |u| <= 8.
defaults:
  - none
  - _self_
saturation: 8.0
