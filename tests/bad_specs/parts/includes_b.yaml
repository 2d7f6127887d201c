# included by include_cycle_b.yaml; goes on to includes_c.yaml
include: [includes_c.yaml]
