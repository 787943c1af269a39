session: bf9feac274eb7efbab34af98fea5ab31
run: 1
completed: [commanded, executed, estimated, updated]
stopped: true
stop_reason: max_runs
