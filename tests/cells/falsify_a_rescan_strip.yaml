# Issue 28 (a): the sample cell with its start pose taught 60 mm from the plug along eta (not
# 180 mm), and the plug's position known only to +/-40 mm along eta: a cable between the jaws' near
# edge and B1's first look is seen on no scan line, and the rescan step sweeps the jaws into it.
# Units: every quantity says its unit; a bare number is read in the unit docs/cell-file.md lists.

robot:
  model: KR 15
  controller: KR C1
  kss_profile: krc1
  base: {x: 1000 mm, y: -250 mm, z: 0 mm, a: 0 deg, b: 0 deg, c: 0 deg}   # $BASE of the gallows area, in $WORLD
  tool: {x: 0 mm, y: 0 mm, z: 200 mm, a: 0 deg, b: 0 deg, c: 0 deg}      # $TOOL: TCP in the middle of the prism

io:
  gripper_open_out: 9        # $OUT: valve that opens the jaws
  gripper_close_out: 10      # $OUT: valve that closes the jaws
  gripper_opened_in: 11      # $IN: reed switch on the cylinder, jaws open
  gripper_closed_in: 12      # $IN: reed switch on the cylinder, jaws closed (on the cable or on nothing)
  b1_in: 17                  # $IN: B1, reflex barrier on top of the gripper
  b2_in: 18                  # $IN: B2, one-way barrier between the jaws
  b1_active: high            # the input is TRUE while the barrier detects the cable
  b2_active: high

gripper:
  aperture: 20 mm
  jaw_shape: prism
  jaw_depth: 40 mm
  closing_time: 0.15 s
  force_limit: 20 N

barriers:
  b1:
    offset: {eta: 30 mm, xi: -10 mm, z: 45 mm}   # B1's lens from the TCP; eta is the paper's Delta_Gripper
    alpha: 2 deg                                 # B1's axis against the feed direction
    range_min: 15 mm
    range_max: 100 mm
    response_time: 15 ms
  b2:
    offset_xi: 0 mm          # the beam crosses the TCP
    response_time: 1 ms

skill:
  name: PICK_DLO
  comment: Pick up cable form A at the gallows
  start: {x: 80 mm, y: 190 mm, z: 800 mm, a: 0 deg, b: 90 deg, c: 0 deg}   # in $BASE; taught close to the plug
  scan_direction: [0, 1, 0]  # eta, base frame
  feed_direction: [1, 0, 0]  # xi, base frame
  v_scan: 0.2 m/s
  v_feed: 0.1 m/s
  v_move: 0.25 m/s
  acc_path: 2.0 m/s^2
  vel_ori: 90 deg/s
  max_scan_length: 300 mm
  d_max: 60 mm               # rescan step; the jaw tips reach 30 mm ahead of B1, so at most 63.5 mm
  delta_s_max: 15 mm         # B1's pulse of a black cable as wide as the aperture (docs/cell-file.md)
  rescans: 2
  retries: 2
  retry_feed_scale: 0.5
  max_feed_length: 150 mm
  guard_timer: 1
  interrupts: {b1_begin: 21, b1_end: 22, b2_begin: 23, b2_end: 24, too_large: 25}

gallows:
  fixture: {x: 150 mm, y: 250 mm, z: 1100 mm}          # where the main plug hangs, in $BASE
  fixture_tolerance: {x: 10 mm, y: 40 mm, z: 5 mm}     # only roughly known (+/-)

cable:
  form: A (black textile tape)
  length: 700 mm
  diameter: 13 mm
  mass_per_length: 0.25 kg/m
  surface: black_tape
  rest_bend: 40 deg          # plastic bend along the whole length
  bend_uncertainty: 15 deg   # +/- spread of that bend from cable to cable
  bending_stiffness: 0.02 N*m^2

envelope:
  start_tolerance: {x: 5 mm, y: 5 mm, z: 2 mm, a: 1 deg}
  operator: {modes: [T1, AUT], override: [10, 100], override_changes: 1, stops: 1}
