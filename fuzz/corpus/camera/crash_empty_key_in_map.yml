%YAML:1.0
a:
  b: 1
  : d
