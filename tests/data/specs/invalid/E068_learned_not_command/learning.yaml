# yaml-language-server: $schema=../../../../../schemas/rpllearn.schema.json
kind: LearningElement
name: ttg_net
hidden_units: 8
cycles: 200
activation: tanh
learning_function: {name: rprop}
---
kind: LearningProblem
name: ttg_problem
control_task: dock
experiences:
  class: dock_experience
  abstraction: time_to_go
learning_element: ttg_net
