# The robot of the paper: a LEGO EV3 driving base with three ultrasonic sensors
# (Rakhmanov et al., "Experimentation on the motion of an obstacle avoiding robot").
# Robot frame: origin at the middle of the wheel axle, x forward, y left, cm and degrees.
name: EV3 driving base, three ultrasonic sensors (paper)

wheels:
  diameter_cm: 5.6        # EV3 Education tyre 56 x 28 mm
  track_width_cm: 12.0    # wheel centre to wheel centre, LEGO Education driving base (measured about 12 cm)

motors:
  left_port: outB         # EV3 large motors on outputs B and C, the LEGO convention
  right_port: outC
  max_speed_deg_s: 1050   # EV3 large motor: 170 rpm no-load (LEGO specification)

# Geometry, chosen so that the paper's numbers work in its 30 cm roads (docs/simulator.md,
# "Calibration"): the robot turns about the middle of its axle, so the axle sits at the
# middle of the body (corners sweep a 9.6 cm circle) and the front sensor is set back
# over the brick. Stopping when it reads 10 cm and backing off 5 cm then leaves the axle
# about 4 cm short of the corner cell's centre, and the robot clears the walls as it turns.
body:
  length_cm: 15.0         # LEGO Education driving base footprint, about 15 x 12 cm
  width_cm: 12.0          # across the tyres
  front_cm: 7.5           # axle to the front bumper: the axle under the middle of the brick (choice)
  mass_kg: 0.75           # guess: brick with 6 AA cells ~0.4 kg, two large motors, three sensors, frame

sensors:                  # EV3 ultrasonic sensors on inputs 1 to 3, on a frame over the brick
  front: {port: in1, x_cm: 4.0, y_cm: 0.0, heading_deg: 0}     # 3.5 cm behind the bumper (choice)
  left:  {port: in2, x_cm: 2.0, y_cm: 5.0, heading_deg: 90}
  right: {port: in3, x_cm: 2.0, y_cm: -5.0, heading_deg: -90}

# Simulator models (backends/sim); the EV3 backend ignores them. Every field is optional,
# the defaults in mazebot/profile.py are the same numbers. "guess" marks a number that no
# documentation gives.
motor_model:
  time_constant_s: 0.05        # guess: first-order lag of the EV3 speed regulator (settles in about 0.15 s)
  tyre_friction: 0.8           # guess: rubber tyre on a wooden board; bounds each tyre's grip, rolling and sideways
  turn_slip_probability: 0.0   # chance that one in-place turn slips; off by default
  turn_slip_fraction: 0.3      # guess: share of the turn's rotation lost when it slips

ultrasonic_model:
  update_period_s: 0.1         # guess: a new distance about ten times a second
  cone_deg: 20                 # guess: total width of the sound cone (LEGO gives none)
  rays: 7                      # rays cast across the cone; the nearest echo wins
  min_range_cm: 3              # LEGO EV3 ultrasonic 45504: 3 to 250 cm; closer reads as 3 cm (guess)
  max_range_cm: 250            # LEGO specification; beyond it the sensor reads 255 (nothing in range)
  resolution_cm: 0.1           # ev3dev US-DIST-CM: tenths of a centimetre (0 to 2550)
  noise_fraction: 0.01         # guess: noise sigma = 1 % of the distance, within LEGO's +/-1 cm at short range
  max_incidence_deg: 45        # guess: a ray meeting a wall more obliquely reflects away (no echo)
  misread_probability: 0.0     # chance of a spurious reading; off by default

# Named overrides of the models above, chosen with a backend option (e.g. --preset paper).
# Without a preset (or with "default") the robot has realistic noise but never misreads
# or slips.
presets:
  paper:                       # the paper's two failures (Table 1: a sensor misread, an incomplete
                               # turn); 100 trials: 47 % escape, docs/results.md
    motor_model:
      turn_slip_probability: 0.055  # guess tuned to Table 1: chance that a turn is incomplete; the
                                    # paper's trials tried 2+4+6+6 = 18 turns and 1 was incomplete
      turn_slip_fraction: 0.75      # guess tuned to Table 1: share of a slipped turn's rotation lost
                                    # (it turns 22.5 of 90 deg); the simulated robot survives losses
                                    # of 0.6 or less, sliding along the walls, so the paper's failure
                                    # needs a severe one
    ultrasonic_model:
      misread_probability: 0.07     # guess tuned to Table 1: chance that a reading (any sensor, 10 a
                                    # second) is spurious, 255 or random; about 1 side comparison in
                                    # 15 goes wrong; misreads then end about as many trials as slips
