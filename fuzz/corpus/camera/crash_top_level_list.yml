%YAML:1.0
- 1
