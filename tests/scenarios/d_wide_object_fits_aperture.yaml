# krlgen falsify: a trial that breaks fits_aperture
# an open jaw struck the 25 mm object (20 mm aperture), up to 1.96 N
# running at 3.10 s: PICK_DLO.src:300  LIN P_TO
# replay: krlgen build tests/cells/falsify_d_wide_object.yaml -o KRC; krlgen verify KRC --scenario tests/scenarios/d_wide_object_fits_aperture.yaml
scenario: 1
property: fits_aperture
margin: -1.455 mm
seed: 1356759781
cable:
  fixture: {x: 150.000 mm, y: 251.543 mm, z: 1098.109 mm}
  bend: 40.000 deg
  bend_heading: 56.105 deg
  diameter: 25.000 mm
  surface: black_tape
call: {v_scan: 0.9211 m/s, v_feed: 0.1000 m/s}
operator: {mode: AUT, override: 100}
