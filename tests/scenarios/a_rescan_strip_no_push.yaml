# krlgen falsify: a trial that breaks no_push
# an open jaw pushed the cable, up to 1.59 N over 40 ms
# running at 3.80 s: PICK_DLO.src:288  LIN P_TO
# replay: krlgen build tests/cells/falsify_a_rescan_strip.yaml -o KRC; krlgen verify KRC --scenario tests/scenarios/a_rescan_strip_no_push.yaml
scenario: 1
property: no_push
margin: -1.085 mm
seed: 3571680688
cable:
  fixture: {x: 150.000 mm, y: 215.157 mm, z: 1100.000 mm}
  bend: 40.000 deg
  bend_heading: 106.597 deg
  diameter: 13.000 mm
  surface: black_tape
call: {v_scan: 0.2000 m/s, v_feed: 0.1000 m/s}
operator: {mode: AUT, override: 100}
