# the older form
session: {id: 0123456789abcdef0123456789abcdef}
driver: sim
scenario: cobot
speed: 1
static_mount: true
creep: false
learning: false
law: adaptive
