# A small micromouse for the contest mazes (mazes/micromouse/): two wheels (differential
# drive) and three distance sensors, front, left and right, in the layout of
# robots/ev3_paper.yaml. It fits the classic contest's 18 cm cells (16.8 cm roads between
# 1.2 cm walls, docs/mazes.md): its body sweeps a 12.8 cm circle turning in place.
# Robot frame: origin at the middle of the wheel axle, x forward, y left, cm and degrees.
# "guess" marks a number that no documentation gives: no particular mouse is modelled.
name: micromouse, two wheels, three distance sensors

wheels:
  diameter_cm: 3.2        # guess: small rubber tyres, the size of many hobby micromice
  track_width_cm: 7.0     # guess: wheel centre to wheel centre, just inside the 8 cm body

motors:
  left_port: outB         # port names as robots/ev3_paper.yaml; only the EV3 backend reads them
  right_port: outC
  max_speed_deg_s: 1050   # guess: 170 rpm at the wheel, the EV3's, so trees tuned for it drive alike

# Geometry: the axle under the middle of the body, so that it turns about its centre and
# sweeps 2 x hypot(5, 4) = 12.8 cm, 4 cm less than the 16.8 cm road.
body:
  length_cm: 10.0         # guess: a compact classic mouse, well inside the contest's 25 x 25 cm limit
  width_cm: 8.0           # guess: across the tyres
  front_cm: 5.0           # axle to the front: the axle in the middle of the body (choice)
  mass_kg: 0.2            # guess: board, two small gear motors, a LiPo cell, sensors

sensors:                  # distance sensors on a board over the axle, looking out of the body
  front: {port: in1, x_cm: 4.5, y_cm: 0.0, heading_deg: 0}     # 0.5 cm behind the front (choice)
  left:  {port: in2, x_cm: 2.0, y_cm: 3.5, heading_deg: 90}    # 0.5 cm inside the side (choice)
  right: {port: in3, x_cm: 2.0, y_cm: -3.5, heading_deg: -90}

# Simulator models (backends/sim); the EV3 backend ignores them. The simulator models its
# distance sensors as ultrasonic ones (a cone of rays); these are robots/ev3_paper.yaml's
# numbers where no better one is known.
motor_model:
  time_constant_s: 0.05        # guess: first-order lag of the speed regulator, as the EV3's
  tyre_friction: 0.8           # guess: rubber tyre on a painted contest floor; bounds each tyre's grip, rolling and sideways
  turn_slip_probability: 0.0   # chance that one in-place turn slips; off by default
  turn_slip_fraction: 0.3      # guess: share of the turn's rotation lost when it slips

ultrasonic_model:
  update_period_s: 0.1         # guess: a new distance about ten times a second
  cone_deg: 20                 # guess: total width of the sensor's cone
  rays: 7                      # rays cast across the cone; the nearest echo wins
  min_range_cm: 3              # guess: closer reads as 3 cm, as the EV3 sensor
  max_range_cm: 250            # guess: as the EV3 sensor; beyond it the sensor reads 255 (nothing in range)
  resolution_cm: 0.1           # guess: tenths of a centimetre, as ev3dev reports
  noise_fraction: 0.01         # guess: noise sigma = 1 % of the distance
  max_incidence_deg: 45        # guess: a ray meeting a wall more obliquely reflects away (no echo)
  misread_probability: 0.0     # chance of a spurious reading; off by default

# Named overrides of the models above, chosen with --preset. Without a preset (or with
# "default") the robot has realistic noise but never misreads or slips.
presets:
  noisy:                       # guess: a mouse that misreads and slips now and then
    motor_model:
      turn_slip_probability: 0.05  # guess: one turn in 20 is incomplete
    ultrasonic_model:
      misread_probability: 0.02    # guess: one reading in 50 is spurious, 255 or random
