session: bf9feac274eb7efbab34af98fea5ab31
run: 1
completed: [commanded]
stopped: false
failure: "the controller refused the command: joint 3 beyond its limit"
