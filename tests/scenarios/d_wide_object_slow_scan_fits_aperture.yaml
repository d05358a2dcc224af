# krlgen falsify: a trial that breaks fits_aperture
# an open jaw struck the 25.059 mm object (20 mm aperture), up to 1.64 N
# running at 2.56 s: PICK_DLO.src:300  LIN P_TO
# replay: krlgen build tests/cells/falsify_d_wide_object.yaml -o KRC; krlgen verify KRC --scenario tests/scenarios/d_wide_object_slow_scan_fits_aperture.yaml
scenario: 1
property: fits_aperture
margin: -1.136 mm
seed: 3964008474
cable:
  fixture: {x: 158.489 mm, y: 251.428 mm, z: 1100.000 mm}
  bend: 40.000 deg
  bend_heading: 6.511 deg
  diameter: 25.059 mm
  surface: black_tape
call: {v_scan: 0.2336 m/s, v_feed: 0.1000 m/s}
operator: {mode: AUT, override: 100}
