# expect: empty_spec.yaml:1: (top level): the spec is empty; start it with 'hybridc: 1'
# a spec with no content
# nothing but comments
