# krlgen falsify: a trial that breaks palm_stop
# the cable reached the palm, up to 0.01 N, 0.327 s after B2's first edge
# running at 2.21 s: PICK_DLO.src:451  LIN P_ALIGN
# replay: krlgen build tests/cells/falsify_c_feed_max.yaml -o KRC; krlgen verify KRC --scenario tests/scenarios/c_feed_max_palm_stop.yaml
scenario: 1
property: palm_stop
margin: -0.014 mm
seed: 707566876
cable:
  fixture: {x: 149.482 mm, y: 243.350 mm, z: 1100.000 mm}
  bend: 40.000 deg
  bend_heading: 292.394 deg
  diameter: 13.000 mm
  surface: black_tape
call: {v_scan: 0.2000 m/s, v_feed: 0.1394 m/s}
operator: {mode: AUT, override: 100}
