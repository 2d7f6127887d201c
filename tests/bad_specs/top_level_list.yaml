# expect: top_level_list.yaml:3: (top level): expected a mapping, got a list of 2
# a list where the spec's mapping is expected
- hybridc: 1
- name: bad_rabbit
