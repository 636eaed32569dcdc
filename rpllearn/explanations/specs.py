"""The explanations of the codes of files, YAML and spec documents (E001 to E074)."""

# The examples and errors are verbatim lines of the corpus and of `rpllearn validate`.

from __future__ import annotations

from typing import Final

from rpllearn.explanations.base import Explanation

__all__ = ["SPEC_EXPLANATIONS"]

#: In the order of :data:`rpllearn.diagnostics.CODES`.
SPEC_EXPLANATIONS: Final[dict[str, Explanation]] = {
    "E001": Explanation(
        "E001",
        "Give a path that exists and is a readable regular file, and keep each spec file under "
        "the size limit (split a large project into several files).",
    ),
    "E002": Explanation(
        "E002",
        "Save the file as UTF-8 (in most editors: *Save with encoding*, UTF-8).",
        case="E002_not_utf8",
        file="state.yaml",
        example="",
        error="error[E002]: byte 0xe9 is not valid UTF-8; save the file as UTF-8",
    ),
    "E003": Explanation(
        "E003",
        "Indent with spaces; YAML does not allow tabs in indentation.",
        case="E003_tab_indentation",
        file="state.yaml",
        example="",
        error="error[E003]: tab character in indentation; YAML indents with spaces",
    ),
    "E004": Explanation(
        "E004",
        "Fix the YAML syntax at the position shown: close the bracket or quote, or quote a value "
        "that contains `:` or `#`.",
        case="E004_yaml_syntax",
        file="state.yaml",
        example="    of: [x, y, theta]\npercept_vector: [x, y, theta, v_trans, v_rot\n"
        "control_vector: [c_trans, c_rot]\n",
        error="error[E004]: expected ',' or ']', but got ':' while parsing a flow sequence",
    ),
    "E005": Explanation(
        "E005",
        "Write the value out where it is used: anchors (`&a`), aliases (`*a`) and merge keys "
        "(`<<`) hide where a value comes from.",
        case="E005_anchor",
        file="state.yaml",
        example="    unit: m\n    observable: true\n    bounds: &field_x [-6.0, 6.0]\n",
        error="error[E005]: YAML anchor 'field_x' is not allowed; write the value out",
    ),
    "E006": Explanation(
        "E006",
        "Keep one of the two keys: a mapping holds each key once.",
        case="E006_duplicate_key",
        file="state.yaml",
        example="    unit: m\n    observable: true\n    unit: cm\n",
        error="error[E006]: duplicate key 'unit'",
    ),
    "E007": Explanation(
        "E007",
        "Make each document a mapping that starts with `kind:` and `name:`.",
        case="E007_missing_name",
        file="robot.yaml",
        example="kind: Robot\n",
        error="error[E007]: document 1 has no 'name'",
    ),
    "E008": Explanation(
        "E008",
        "Use one of the document kinds listed in the message (the spelling is case-sensitive).",
        case="E008_unknown_kind",
        file="robot.yaml",
        example="kind: Robott\n",
        error="error[E008]: unknown kind 'Robott'; did you mean 'Robot'? (kinds: StateVariables, "
        "FeatureLanguage, ExperienceClass, DistributionParameters, Distribution, "
        "ControlTask, LearningElement, LearningProblem, Robot, World)",
    ),
    "E009": Explanation(
        "E009",
        "Point `rpllearn validate` at a directory holding `.yaml` files, or at the files "
        "themselves.",
        case="E009_no_files",
        file=None,
        example="",
        error="error[E009]: no .yaml files in tests/data/specs/invalid/E009_no_files",
    ),
    "E010": Explanation(
        "E010",
        "Remove the key or correct its spelling (the message suggests the closest known key); the "
        "reference lists the keys of every kind.",
        case="E010_unknown_key",
        file="state.yaml",
        example="    dim: x\n    unit: m\n    observeable: true\n",
        error="error[E010]: unknown key 'observeable'; did you mean 'observable'?",
    ),
    "E011": Explanation(
        "E011",
        "Add the key named in the message; the reference lists which keys are required.",
        case="E011_missing_key",
        file="state.yaml",
        example="    observable: true\n    bounds: [-6.0, 6.0]\n  - name: y\n",
        error="error[E011]: missing required key 'unit'",
    ),
    "E012": Explanation(
        "E012",
        "Give the value the type the reference names: a number without quotes, `true`/`false` for "
        "a flag, a name of letters, digits and `_`, or exactly one of the alternatives the "
        "message lists.",
        case="E012_wrong_type",
        file="state.yaml",
        example="    unit: m\n    observable: true\n    bounds: [-6.0, six]\n",
        error="error[E012]: variables.0.bounds.1: Input should be a valid number",
    ),
    "E020": Explanation(
        "E020",
        "Rename one of the two: documents, state variables, parameters, features and goal "
        "parameters share one namespace.",
        case="E020_duplicate_document_name",
        file="distributions.yaml",
        example="kind: Distribution\nname: medium_curves\n",
        error="error[E020]: 'medium_curves' is already defined at distributions.yaml:15:7",
    ),
    "E021": Explanation(
        "E021",
        "Name a document that exists (the message suggests the closest name), or add the missing "
        "document.",
        case="E021_unresolved_reference",
        file="experience.yaml",
        example="name: nav_experience\nlearning_tasks: [navigate_without_orientation]\n"
        "feature_language: nav_feature\n",
        error="error[E021]: no FeatureLanguage named 'nav_feature'; did you mean 'nav_features'?",
    ),
    "E022": Explanation(
        "E022",
        "Refer to a document of the kind the key expects (the message names both kinds).",
        case="E022_wrong_kind",
        file="experience.yaml",
        example="feature_language: nav_features\nparameters: nav_distribution\n"
        "distribution: nav_distribution\n",
        error="error[E022]: 'nav_distribution' is a DistributionParameters, not a Distribution",
    ),
    "E023": Explanation(
        "E023",
        "Keep exactly one document of that kind in the project (one `StateVariables`, at most one "
        "`Robot` and one `World`).",
        case="E023_two_robots",
        file="robot2.yaml",
        example="kind: Robot\nname: pioneer2\n",
        error="error[E023]: only one Robot document is allowed; the first is 'pioneer1' at "
        "robot.yaml:4:7",
    ),
    "E030": Explanation(
        "E030",
        "Write the meaning as `quantity(entity)` with a quantity and `dim` the simulator provides "
        "(see docs/simulator.md); a quantity of the ball needs a `ball:` in the `World` document.",
        case="E030_unknown_meaning",
        file="state.yaml",
        example="    bounds: [-4.0, 4.0]\n  - name: theta\n    meaning: heading(robot)\n",
        error="error[E030]: unknown physical meaning 'heading(robot)'; write quantity(entity) "
        "with one of: position, orientation, velocity, command, distance, bearing; did you "
        "mean 'orientation'?",
    ),
    "E031": Explanation(
        "E031",
        "Give the variable a unit of the meaning's dimension (an orientation in `deg` or `rad`, a "
        "position in `m` or `cm`, an acceleration command in `m/s**2`).",
        case="E031_acceleration_command_in_m_per_s",
        file="state.yaml",
        example="    meaning: command(robot)\n    dim: translational\n    unit: m/s\n",
        error="error[E031]: unit 'm/s' is a length/time, but a command (translational) is a "
        "length/time**2",
    ),
    "E032": Explanation(
        "E032",
        "Declare the variable `observable: true`, or leave it out of the percept vector (or the "
        "task's `percepts`).",
        case="E032_percept_not_observable",
        file="state.yaml",
        example="    meaning: pose(robot)\n    of: [x, y, theta]\n"
        "percept_vector: [x, y, theta, v_trans, v_rot, c_trans]\n",
        error="error[E032]: 'c_trans' is in the percept vector but is not observable",
    ),
    "E033": Explanation(
        "E033",
        "Declare the variable `controllable: true`, or leave it out of the control signal vector "
        "(or the task's `controls`).",
        case="E033_control_not_controllable",
        file="state.yaml",
        example="    of: [x, y, theta]\npercept_vector: [x, y, theta, v_trans, v_rot]\n"
        "control_vector: [c_trans, c_rot, v_rot]\n",
        error="error[E033]: 'v_rot' is in the control signal vector but is not controllable",
    ),
    "E034": Explanation(
        "E034",
        "Declare the variable `observable: true` or `controllable: true`, or remove it.",
        case="E034_neither_observable_nor_controllable",
        file="state.yaml",
        example="    unit: m/s\n    observable: true\n  - name: v_rot\n",
        error="error[E034]: 'v_rot' is neither observable nor controllable",
    ),
    "E035": Explanation(
        "E035",
        "Write the bounds as `[low, high]` with low below high.",
        case="E035_bounds_inverted",
        file="state.yaml",
        example="    unit: m\n    observable: true\n    bounds: [4.0, -4.0]\n",
        error="error[E035]: bounds [4.0, -4.0] are empty or inverted: write [low, high]",
    ),
    "E036": Explanation(
        "E036",
        "Use a unit pint knows (`m`, `cm`, `s`, `deg`, `rad`, `m/s`, `deg/s`, ...); the message "
        "suggests the closest one.",
        case="E036_unknown_unit",
        file="state.yaml",
        example="    meaning: velocity(robot)\n    dim: translational\n    unit: m/sek\n",
        error="error[E036]: unknown unit 'm/sek'; did you mean 'm/s'?",
    ),
    "E040": Explanation(
        "E040",
        "List only state variables and features of the class's feature language in the "
        "abstraction.",
        case="E040_abstraction_element",
        file="experience.yaml",
        example="    inputs: [d, phi]\n    outputs: [c_trans, c_rot]\n"
        "    keep: [elapsed, d_theta]\n",
        error="error[E040]: 'd_theta' is neither a state variable nor a feature of "
        "'nav_features'; did you mean 'dtheta'?",
    ),
    "E041": Explanation(
        "E041",
        "Negate only elements of the abstraction (its inputs, outputs or kept elements).",
        case="E041_reflect_negate",
        file="experience.yaml",
        example="      when: phi < 0 deg\n      negate: [phi, c_rot, theta]\n",
        error="error[E041]: 'theta' is negated but is not part of abstraction 'reflected'",
    ),
    "E042": Explanation(
        "E042",
        "Use only parameters that the class's `DistributionParameters` document declares (or "
        "declare the parameter there).",
        case="E042_detect_parameter",
        file="experience.yaml",
        example="      negate: [phi, c_rot, dtheta]\ndetect:\n"
        "  parameters: [x_s, y_s, theta_s, theta_ende]\n",
        error="error[E042]: detect parameter 'theta_ende' is not a parameter of "
        "'nav_distribution'; did you mean 'theta_end'?",
    ),
    "E043": Explanation(
        "E043",
        "Let the collect plan `drive` only controllable state variables, and give it at least one "
        "`drive` step.",
        case="E043_drive_not_controllable",
        file="experience.yaml",
        example="      - go_to:\n          pose: {x: x_s, y: y_s, theta: theta_s}\n"
        "      - drive: {c_trans: translation, v_rot: rotation}\n",
        error="error[E043]: drive sets controllable state variables, not 'v_rot'",
    ),
    "E044": Explanation(
        "E044",
        "Declare the feature in a unit of its expression's dimension, or fix the expression.",
        case="E044_feature_unit",
        file="features.yaml",
        example="    description: time taken to reach the point\n    expr: t - t_start\n"
        "    unit: m\n",
        error="error[E044]: feature 'elapsed' is declared in m (length) but its expression is in "
        "s (time)",
    ),
    "E045": Explanation(
        "E045",
        "Write the quantity in a unit of the dimension the message expects (a time in `s`, a "
        "length in `m`, a goal in a unit of the variable it binds).",
        case="E045_robot_dimension",
        file="robot.yaml",
        example="name: pioneer1\ncontrol_cycle: 0.1 s\nwheel_base: 0.33 s\n",
        error="error[E045]: '0.33 s' is a time, expected a length",
    ),
    "E046": Explanation(
        "E046",
        "Write the command latency as a whole number of control cycles (`0 s` for none): the "
        "simulator applies a command that many cycles after it is given. Without "
        "`command_latency` the default is 0.1 s, which needs a cycle that divides it.",
        case="E046_latency_not_whole_cycles",
        file="robot.yaml",
        example="control_cycle: 0.1 s\ncommand_latency: 0.15 s\n",
        error="error[E046]: command_latency 0.15 s is 1.5 control cycles of 0.1 s: the "
        "simulator delays a command by whole cycles; write 1 or 2 cycles (e.g. 0.1 s or 0.2 s)",
    ),
    "E050": Explanation(
        "E050",
        "Keep the values inside the parameter's `range`, or widen the range in the "
        "`DistributionParameters` document.",
        case="E050_outside_range",
        file="distributions.yaml",
        example="of: nav_distribution\nvalues:\n"
        "  rotation: {systematic: {range: [20.0, 200.0], step: 1.0}}\n",
        error="error[E050]: 200.0 deg/s is outside the range [1.0, 180.0] of 'rotation'",
    ),
    "E051": Explanation(
        "E051",
        "Give `systematic.step` a value above 0.",
        case="E051_step_not_positive",
        file="distributions.yaml",
        example="values:\n  rotation: {systematic: {range: [20.0, 60.0], step: 1.0}}\n"
        "  translation: {systematic: {range: [0.2, 1.0], step: 0.0}}\n",
        error="error[E051]: step 0.0 of 'translation' must be positive",
    ),
    "E052": Explanation(
        "E052",
        "Give `random` a count `n` above 0 and a `seed`, so that the values can be drawn again.",
        case="E052_random_without_seed",
        file="distributions.yaml",
        example="of: nav_distribution\nvalues:\n  rotation: {random: {n: 20}}\n",
        error="error[E052]: random values of 'rotation' need a seed to be reproducible",
    ),
    "E053": Explanation(
        "E053",
        "Vary only parameters with a `range`; a `constant` parameter takes its value.",
        case="E053_constant_varied",
        file="distributions.yaml",
        example="  rotation: {systematic: {range: [20.0, 60.0], step: 1.0}}\n"
        "  translation: {systematic: {range: [0.2, 1.0], step: 0.05}}\n"
        "  theta_end: {list: [90.0, 180.0]}\n",
        error="error[E053]: 'theta_end' is constant in 'nav_distribution' and cannot be varied",
    ),
    "E054": Explanation(
        "E054",
        "Give the ranged parameter values in the distribution (`systematic`, `random` or `list`), "
        "or make it a `constant`.",
        case="E054_no_values",
        file="distributions.yaml",
        example="name: medium_curves\nof: nav_distribution\nvalues:\n"
        "  rotation: {systematic: {range: [20.0, 60.0], step: 1.0}}\n",
        error="error[E054]: parameter 'translation' has a range in 'nav_distribution' but no "
        "values here",
    ),
    "E055": Explanation(
        "E055",
        "Give every parameter of a joint group the same number of values, list each in one group "
        "only, and only parameters the distribution varies.",
        case="E055_joint_sizes",
        file="distributions.yaml",
        example="  rotation: {systematic: {range: [20.0, 60.0], step: 1.0}}\n"
        "  translation: {systematic: {range: [0.2, 1.0], step: 0.05}}\n"
        "joint: [[rotation, translation]]\n",
        error="error[E055]: joint parameters vary together and need as many values each "
        "(rotation: 41, translation: 17)",
    ),
    "E056": Explanation(
        "E056",
        "Write a finite range as `[low, high]` with low below high.",
        case="E056_range_inverted",
        file="robot.yaml",
        example="kind: World\nname: robocup_field\nx_range: [6 m, -6 m]\n",
        error="error[E056]: x_range is empty or inverted",
    ),
    "E057": Explanation(
        "E057",
        "Ask for fewer random values (`n`), or split the collection into several distributions.",
        case="E057_random_too_many",
        file="distributions.yaml",
        example="of: nav_distribution\nvalues:\n  rotation: {random: {n: 20000000, seed: 1}}\n",
        error="error[E057]: 20000000 random values of 'rotation' are more than the limit of "
        "10000000",
    ),
    "E058": Explanation(
        "E058",
        "Use coarser steps or fewer values, or vary parameters jointly (`joint`) instead of as a "
        "cross product.",
        case="E058_too_many_parameterizations",
        file="distributions.yaml",
        example="name: dense_curves\nof: nav_distribution\nvalues:\n"
        "  rotation: {systematic: {range: [20.0, 180.0], step: 0.01}}\n"
        "  translation: {systematic: {range: [0.2, 1.0], step: 0.0001}}\n",
        error="error[E058]: 128024001 parameterizations (rotation 16001 x translation 8001) are "
        "more than the limit of 10000000 for one distribution; use coarser steps, fewer "
        "values, or vary parameters jointly",
    ),
    "E060": Explanation(
        "E060",
        "Make the element's `inputs`/`outputs` match the abstraction (or leave them out), and use "
        "only inputs the control task's goal can provide when the routine runs.",
        case="E060_size_mismatch",
        file="learning.yaml",
        example="      by: elapsed\n      cells: {d: 0.05 m, phi: 2 deg}\n"
        "learning_element: nav_learning_element\n",
        error="error[E060]: learning element 'nav_learning_element' declares 3 inputs, but "
        "abstraction 'plain' gives 2",
    ),
    "E061": Explanation(
        "E061",
        "Use one of the learning systems, activations or learning functions the message lists.",
        case="E061_unknown_activation",
        file="learning.yaml",
        example="hidden_units: 5\ncycles: 50\nactivation: logistc\n",
        error="error[E061]: unknown activation 'logistc'; did you mean 'logistic'? (one of: "
        "logistic, tanh, relu)",
    ),
    "E062": Explanation(
        "E062",
        "Select by elements of the abstraction the learning problem learns from.",
        case="E062_selection_element",
        file="learning.yaml",
        example="  distribution: medium_curves_fast\n  selection:\n    where: v_trans >= 0.6 m/s\n",
        error="error[E062]: 'v_trans' is not an element of abstraction 'reflected'; did you mean "
        "'c_trans'?",
    ),
    "E063": Explanation(
        "E063",
        "Use one of the programmed routines listed in docs/simulator.md.",
        case="E063_unknown_routine",
        file="tasks.yaml",
        example="routines:\n  - name: pure_pursuit\n    programmed: pure_persuit\n",
        error="error[E063]: no programmed routine 'pure_persuit'; did you mean 'pure_pursuit'? "
        "(available: pure_pursuit, bezier, turn)",
    ),
    "E064": Explanation(
        "E064",
        "Let each goal parameter `binds:` a state variable.",
        case="E064_goal_not_variable",
        file="tasks.yaml",
        example="goal:\n  x_goal: {binds: x, unit: m}\n  y_goal: {binds: why, unit: m}\n",
        error="error[E064]: goal binds 'why', which is not a state variable",
    ),
    "E065": Explanation(
        "E065",
        "Use only the parameters the programmed routine takes (listed in the message and "
        "docs/simulator.md).",
        case="E065_routine_parameter",
        file="tasks.yaml",
        example="    parameters:\n      v_max: 1.0 m/s\n      lookahed: 0.5 m\n",
        error="error[E065]: routine 'pure_pursuit' takes no parameter 'lookahed' (it takes: "
        "v_max, omega_max, decel, turn_in_place, heading_gain, min_distance)",
    ),
    "E066": Explanation(
        "E066",
        "Give the control task a goal the routine needs, or name a `subtask` whose goal the "
        "routine can set.",
        case="E066_routine_needs_goal",
        file="tasks.yaml",
        example="  - name: face\n    programmed: turn\n",
        error="error[E066]: routine 'turn' needs a goal for orientation(robot); control task "
        "'navigate_without_orientation' binds none",
    ),
    "E067": Explanation(
        "E067",
        "List under `learned_from` only learning problems whose `control_task` is this task.",
        case="E067_learned_other_task",
        file="tasks.yaml",
        example="  - name: learned\n    learned_from: [variant_1]\n",
        error="error[E067]: learning problem 'variant_1' learns 'navigate_without_orientation', "
        "not 'navigate_with_orientation'",
    ),
    "E068": Explanation(
        "E068",
        "Let a routine's `outputs` set only commands of its control task (its `controls`, by "
        "default the controllable variables).",
        case="E068_output_not_command",
        file="tasks.yaml",
        example="    outputs:\n      c_trans: min(0.5 m/s, gain * hypot(x - x_goal, y - y_goal))\n"
        "      v_rot: 0 deg/s\n",
        error="error[E068]: 'v_rot' is not a command of 'navigate_without_orientation' (commands: "
        "c_rot, c_trans)",
    ),
    "E069": Explanation(
        "E069",
        "Give the step an `until:` condition, or make it a routine that finishes by itself.",
        case="E069_step_never_ends",
        file="tasks.yaml",
        example="      - outputs: {c_trans: 0.1 m/s, c_rot: 0 deg/s}\n",
        error="error[E069]: step 2 of the sequence never ends, so the steps after it never run: "
        "give it 'until: <condition>'",
    ),
    "E070": Explanation(
        "E070",
        "Set at the start of a test task only the settable state variables the message lists.",
        case="E070_initial_not_settable",
        file="tasks.yaml",
        example="    y: {uniform: [-3 m, 3 m]}\n    theta: {uniform: [-180 deg, 180 deg]}\n"
        "    c_trans: {uniform: [0 m/s, 1 m/s]}\n",
        error="error[E070]: the simulator cannot set 'c_trans' (command(robot) translational) at "
        "the start of a test task (settable: x, y, theta, v_trans, v_rot)",
    ),
    "E071": Explanation(
        "E071",
        "Give every goal parameter values under `evaluation.goal`, and only goal parameters of "
        "the task.",
        case="E071_goal_without_values",
        file="tasks.yaml",
        example="    y: {uniform: [-3 m, 3 m]}\n    theta: {uniform: [-180 deg, 180 deg]}\n"
        "  goal:\n    x_goal: initial(x) + distance * cos(bearing)\n"
        "    y_goal: initial(y) + distance * sin(bearing)\n",
        error="error[E071]: goal parameter 'theta_goal' has no test values: give it values under "
        "'evaluation.goal'",
    ),
    "E072": Explanation(
        "E072",
        "Loosen the `require` conditions or draw values that meet them more often.",
        case="E072_require_unmet",
        file="tasks.yaml",
        example="    - hypot(x_goal - initial(x), y_goal - initial(y)) > 6 m\n",
        error="error[E072]: only 0 of 100 test tasks meet the required conditions after 1000 "
        "rounds of drawing: the values drawn rarely satisfy this condition",
    ),
    "E073": Explanation(
        "E073",
        "Draw initial positions inside the field, or add a `require` that keeps them there.",
        case="E073_outside_field",
        file="tasks.yaml",
        example="    bearing: {uniform: [-180 deg, 180 deg]}\n  initial:\n"
        "    x: {uniform: [-7 m, 7 m]}\n",
        error="error[E073]: 8 of 100 test tasks have initial 'x' outside the field [-6, 6] m "
        "(task 1: -6.15124 m); narrow the values or add a 'require'",
    ),
    "E074": Explanation(
        "E074",
        "Put the log at the path given (relative to the spec file) or correct `from_log.file`.",
        case="E074_log_missing",
        file="kick.yaml",
        example="of: kick_parameters\nfrom_log:\n  file: logs/last_game.jsonl\n",
        error="error[E074]: cannot read the log logs/last_game.jsonl: No such file or directory",
    ),
}
