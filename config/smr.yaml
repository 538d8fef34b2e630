# Simple mechanical rectifier (disk-mass system, reference section 3.2.1, eq. 3.9).
# rho = position of the point mass on the disk, speed = disk angular velocity (rad/s).
/**:
  ros__parameters:
    scenario: smr
    model: smr
    objective: power
    speed: 1.0
    frequency: 0.0
    frequency_min: 0.0
    frequency_max: 0.0
    max_amplitude: 0.0
    amplitude_measure: shape_norm
    samples_per_cycle: 64
    smr:
      mass: 0.1
      friction: 1.0
      actuator_loss: 0.5
      bearing_friction: 0.2
      disk_inertia: 1.0
