# included by includes_b.yaml; includes include_cycle_b.yaml, which closes the cycle
include: [../include_cycle_b.yaml]
