name: constant
value: 0.0
