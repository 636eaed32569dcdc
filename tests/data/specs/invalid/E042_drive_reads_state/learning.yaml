# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# learning element nav_learning_element, use system SNNS (paper, section 3.3).
kind: LearningElement
name: nav_learning_element
system: torch
hidden_units: 5
cycles: 50
activation: logistic
learning_function:
  name: rprop
  delta0: 0.1
  delta_max: 50.0
  alpha: 0.0
---
# Variant 1: no symmetry exploited, the full distribution.
kind: LearningProblem
name: variant_1
control_task: navigate_without_orientation
experiences:
  class: nav_experience
  abstraction: plain
  distribution: medium_curves
  selection:
    most_efficient:
      by: elapsed
      cells: {d: 0.05 m, phi: 2 deg}
learning_element: nav_learning_element
---
# Variant 2: reflection along the x-axis, the full distribution.
kind: LearningProblem
name: variant_2
control_task: navigate_without_orientation
experiences:
  class: nav_experience
  abstraction: reflected
  distribution: medium_curves
  selection:
    most_efficient:
      by: elapsed
      cells: {d: 0.05 m, phi: 2 deg}
learning_element: nav_learning_element
---
# Variant 3: reflection, and fewer slow experiences.
kind: LearningProblem
name: variant_3
control_task: navigate_without_orientation
experiences:
  class: nav_experience
  abstraction: reflected
  distribution: medium_curves_fast
  selection:
    where: c_trans >= 0.6 m/s
    most_efficient:
      by: elapsed
      cells: {d: 0.05 m, phi: 2 deg}
learning_element: nav_learning_element
