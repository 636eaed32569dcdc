# The features of a lane-change skill, chosen to exercise every function of the expression
# language with nan, infinities, signed zeros, huge and tiny values: the abstract
# experiences' views must compute them as the generated numpy code does
# (tests/runtime/test_abstract_views.py).
kind: FeatureLanguage
name: sidestep_features
features:
  - {name: dx, expr: "px - initial(px)", unit: mm}
  - {name: dy, expr: "py - initial(py)", unit: mm}
  - {name: fwd, description: progress along the start heading, expr: "dx * cos(initial(yaw)) + dy * sin(initial(yaw))", unit: mm}
  - {name: lat, description: lateral offset from the start line (left positive), expr: "dy * cos(initial(yaw)) - dx * sin(initial(yaw))", unit: mm}
  - {name: dist_pow, expr: "(fwd ** 2 + lat ** 2) ** 0.5", unit: cm}
  - {name: dist_h, expr: "hypot(fwd, lat)", unit: mm}
  - {name: bearing, expr: "atan2(lat, fwd)", unit: deg}
  - {name: turned, expr: "angle_diff(yaw, initial(yaw))", unit: deg}
  - {name: misalign, expr: "wrap_angle(bearing - turned + 180 deg)", unit: deg}
  - {name: lat_clip, expr: "clip(lat, -200 mm, 200 mm)", unit: mm}
  - {name: side, expr: "sign(lat)", unit: ""}
  - {name: spread, expr: "max(abs(fwd), abs(lat), 1 mm)", unit: mm}
  - {name: tight, expr: "min(abs(fwd), abs(lat), dist_h)", unit: mm}
  - {name: cube, expr: "(lat / 1000 mm) ** 3", unit: ""}
  - {name: slope, description: lat per fwd (0/0 at the first step), expr: "lat / fwd", unit: ""}
  - {name: pace, expr: "vel if vel > 0.5 km/h else 0 km/h", unit: m/s}
  - {name: elapsed, expr: "t - t_start", unit: ms}
  - {name: remaining, expr: "final(t) - t", unit: ms}
  - {name: to_end, expr: "hypot(final(px) - px, final(py) - py)", unit: mm}
  - {name: final_turn, expr: "angle_diff(final(yaw), yaw)", unit: deg}
  - {name: lower, expr: "min_travel_time(dist_h, initial(vel), 4.32 km/h, 1.5 m/s**2)", unit: ms}
  - {name: slack, expr: "elapsed - lower", unit: s}
  - {name: rate_ok, expr: "1 if abs(yaw_rate) <= 60 deg/s and not (vel < 0 km/h) else -1", unit: ""}
  - {name: z_max, description: signed zero through max, expr: "atan2(0 mm, max(0 mm, -dx))", unit: deg}
  - {name: z_min, expr: "atan2(0 mm, min(-dx, 0 mm, 5 mm))", unit: deg}
  - {name: z_inv, expr: "1 mm / max(0 mm, -dx)", unit: ""}
  - {name: inf_q, expr: "(lat + 1 mm) / fwd", unit: ""}
  - {name: nan_q, expr: "lat / fwd", unit: ""}
  - {name: n_min3, expr: "min(nan_q, 1, 2)", unit: ""}
  - {name: n_max3, expr: "max(2, nan_q, 1)", unit: ""}
  - {name: n_clip, expr: "clip(nan_q, -1, 1)", unit: ""}
  - {name: n_sign, expr: "sign(nan_q)", unit: ""}
  - {name: n_if, expr: "1 if nan_q > 0 or nan_q != nan_q else -1", unit: ""}
  - {name: n_cmp, expr: "1 if not (nan_q <= 0) else -1", unit: ""}
  - {name: i_wrap, expr: "wrap_angle(inf_q * 1 deg)", unit: deg}
  - {name: i_diff, expr: "angle_diff(inf_q * 1 deg, initial(yaw))", unit: deg}
  - {name: i_mtt, expr: "min_travel_time(inf_q * 1 mm, 0 m/s, 1 m/s, 1 m/s**2)", unit: s}
  - {name: n_mtt, expr: "min_travel_time(nan_q * 1 mm, initial(vel), 1 m/s, 1 m/s**2)", unit: s}
  - {name: neg_mtt, expr: "min_travel_time(lat, -initial(vel), 1 m/s, 1 m/s**2)", unit: s}
  - {name: i_hyp, expr: "hypot(inf_q * 1 mm, nan_q * 1 mm)", unit: mm}
  - {name: big_hyp, expr: "hypot(fwd * 1e200, lat * 1e200)", unit: mm}
  - {name: tiny_hyp, expr: "hypot(fwd * 1e-200, lat * 1e-200)", unit: mm}
  - {name: sq_neg, expr: "sqrt(lat * 1 mm)", unit: mm}
  - {name: pw_half, expr: "(-dx / 1 mm) ** 0.5", unit: ""}
  - {name: pw_third, expr: "(lat / 1 mm) ** (1 / 3)", unit: ""}
  - {name: pw_inv, expr: "(lat / 1 mm) ** -1", unit: ""}
  - {name: lg0, expr: "log(abs(lat) / 1 mm)", unit: ""}
  - {name: ex_big, expr: "exp(fwd / 1 mm)", unit: ""}
  - {name: as2, expr: "asin(clip(lat / 10 mm, -2, 2))", unit: deg}
  - {name: ac2, expr: "acos(side * 2)", unit: deg}
  - {name: tn, expr: "tan(misalign)", unit: ""}
