# Leech swimming with a straight nominal posture (reference section 3.2.2, "Serpentine gait";
# parameters of appendix 6.2): 18 identical links, no joint stiffness or damping,
# c_n,i = 0.8 l_i and c_t,i = 0.1 l_i N s/m with l_i = length / (2 n) the HALF-length of a link.
# Negative speed = swimming towards -x (head first; the head is link 1).
/**:
  ros__parameters:
    scenario: leech
    model: link_chain
    objective: power
    speed: -0.157
    frequency: 0.0
    frequency_min: 0.0
    frequency_max: 0.0
    max_amplitude: 0.0
    amplitude_measure: shape_norm
    samples_per_cycle: 64
    link_chain:
      n_links: 18
      mass: 0.0011
      length: 0.1073
      cn_per_half_length: 0.8
      ct_per_half_length: 0.1
      inertia_rule: rod
      posture: straight
      stiffness_from_posture: false
