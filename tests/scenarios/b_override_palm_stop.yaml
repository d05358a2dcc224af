# krlgen falsify: a trial that breaks palm_stop
# the cable reached the palm, up to 0.15 N, 0.307 s after B2's first edge
# running at 6.60 s: PICK_DLO.src:300  LIN P_TO
# replay: krlgen build tests/cells/falsify_b_override.yaml -o KRC; krlgen verify KRC --scenario tests/scenarios/b_override_palm_stop.yaml
scenario: 1
property: palm_stop
margin: -0.151 mm
seed: 2036452779
cable:
  fixture: {x: 150.000 mm, y: 250.000 mm, z: 1100.000 mm}
  bend: 40.000 deg
  bend_heading: 256.024 deg
  diameter: 17.757 mm
  surface: black_tape
call: {v_scan: 0.2000 m/s, v_feed: 0.1000 m/s}
operator:
  mode: T1
  override: 30
  override_changes:
  - {at: 6.167 s, override: 92}
