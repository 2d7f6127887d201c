# included by include_cycle_a.yaml; includes it back
include: [../include_cycle_a.yaml]
