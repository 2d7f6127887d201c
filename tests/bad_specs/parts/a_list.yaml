# a list, not a mapping of top-level keys
- robot
- domains
