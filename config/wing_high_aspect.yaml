# Simple high-aspect-ratio rectangular wing (section 4.2.2): 5 rows x 15 columns, speed 2 chords/s.
# Flapping-wing (batoid) rectifier, reference chapter 4; model choices in docs/batoid.md.
# Velocity axes of the model are (y, x, z): speed is along the swimming direction y.
# Actuators are the row curvatures (4.9), named <wing>_rRR_cCC (rows from the head,
# columns from the body); their displacements are second differences in metres.
# Default tip bound: 0.3 x the half span (docs/batoid.md); max_amplitude: 0 removes it.
/**:
  ros__parameters:
    scenario: wing_high_aspect
    model: batoid
    objective: power
    speed: 0.1
    frequency: 10.0
    frequency_min: 0.5
    frequency_max: 100.0
    max_amplitude: 0.054
    amplitude_measure: tip
    samples_per_cycle: 64
    batoid:
      species: atlantic
      grid: simple
      body_dof: free
      reduction: full
      aspect: high
      simple_thickness: 0.005
      twist_weight: 0.0
