# Bad input: the top level is a list, not a mapping of sections.
- vehicle
- initial
