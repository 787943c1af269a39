session: {id: 0123456789abcdef0123456789abcdef}
driver: sim
scenario: thesis
? {a: 1}
: 2
