%YAML:1.0
comment: Asctec Firefly MAV (a tiny made-up sequence for the tests)
