# The smallest workcell that predicts: a replayed session and one area.
reachflow: 1
sensor: {type: replay, positions: session.csv}
areas:
  N: {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
