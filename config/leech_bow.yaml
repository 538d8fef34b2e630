# Leech-like chain at the bow posture "(" (reference section 3.2.2, "Propulsive extremities"):
# eta_i linear from pi - 0.068 to 0.068 rad, moving to the left at 0.1 m/s; the joint
# stiffnesses are solved from the first condition of (2.5) at the scenario speed (the loader
# passes `speed` as link_chain.nominal_speed). The amplitude bound ||theta_hat||^2 = 10 of the
# reference is max_amplitude = sqrt(10) on the shape norm, reached through beta (3.2).
/**:
  ros__parameters:
    scenario: leech_bow
    model: link_chain
    objective: power
    speed: -0.1
    frequency: 0.0
    frequency_min: 0.0
    frequency_max: 0.0
    max_amplitude: 3.1622776601683795
    amplitude_measure: shape_norm
    samples_per_cycle: 64
    link_chain:
      n_links: 18
      mass: 0.0011
      length: 0.1073
      cn_per_half_length: 0.8
      ct_per_half_length: 0.1
      inertia_rule: rod
      posture: bow
      bow_end_angle: 0.068
      stiffness_from_posture: true
      posture_strict: true
