# Atlantic ray, rectangular grid (Table 4.1), observed frequency (Table 4.4), 2 body lengths/s.
# Flapping-wing (batoid) rectifier, reference chapter 4; model choices in docs/batoid.md.
# Velocity axes of the model are (y, x, z): speed is along the swimming direction y.
# Actuators are the row curvatures (4.9), named <wing>_rRR_cCC (rows from the head,
# columns from the body); their displacements are second differences in metres.
# Default tip bound: 0.3 x the half span (docs/batoid.md); max_amplitude: 0 removes it.
/**:
  ros__parameters:
    scenario: atlantic_rect
    model: batoid
    objective: power
    speed: 0.4
    frequency: 15.7
    frequency_min: 0.5
    frequency_max: 100.0
    max_amplitude: 0.03
    amplitude_measure: tip
    samples_per_cycle: 64
    batoid:
      species: atlantic
      grid: rect
      body_dof: free
      reduction: full
