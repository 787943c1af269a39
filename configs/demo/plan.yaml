# The trials of `vilc demo` (experiment/demo.h), as data.
#
# Every trial is a simulated session of the scenario below with the learning
# law `law` at `speed` (the controller's speed override) for `runs` runs. A
# trial's kind names its part of the summary (docs/report.md):
#   learning  thesis Tables 4.6-4.8 and Figs. 4.10-4.12
#   static    thesis Table 4.5: the reference mount in every run, no learning
#   drift     thesis Fig. 4.9: the flexible mount without learning
# drift_prediction: true lets the law learn the creep of the mount one run
# ahead (ilc/drift_prediction.h) with the gain below.
scenario: thesis
# The thesis mount droops by 0.3 rad: near the wrist singularity of the path
# the wrist joints must move by more than 1 rad to compensate (rad per run).
max_step: 0.5
# The demo shows the whole way down to the noise floor: no early stop.
stop: {position_ate: 1.0e-9, rotation_ate: 1.0e-9}
# The drift prediction takes the whole change of the last run ahead.
drift_gain: 1.0
modes:
  # `vilc demo`: a few minutes on 2 cores, the thesis camera binned 4x4.
  default:
    camera: ../cameras/photonfocus_binned4.yaml
    trials:
      - {law: thesis, speed: 0.4, runs: 35}
      - {law: norm-optimal, speed: 0.4, runs: 15}
      - {law: norm-optimal, speed: 0.4, runs: 15, drift_prediction: true}
  # `vilc demo --full`: the whole thesis experiment at 2048x1088 (hours).
  full:
    camera: ../cameras/photonfocus.yaml
    trials:
      - {law: thesis, speed: 0.1, runs: 100}
      - {law: norm-optimal, speed: 0.1, runs: 100}
      - {kind: static, law: thesis, speed: 0.1, runs: 20}
      - {law: thesis, speed: 0.2, runs: 100}
      - {law: norm-optimal, speed: 0.2, runs: 100}
      - {kind: static, law: thesis, speed: 0.2, runs: 20}
      - {law: thesis, speed: 0.3, runs: 100}
      - {law: norm-optimal, speed: 0.3, runs: 100}
      - {kind: static, law: thesis, speed: 0.3, runs: 20}
      - {law: thesis, speed: 0.4, runs: 100}
      - {law: norm-optimal, speed: 0.4, runs: 100}
      - {kind: static, law: thesis, speed: 0.4, runs: 20}
      - {kind: drift, law: thesis, speed: 0.4, runs: 200}
