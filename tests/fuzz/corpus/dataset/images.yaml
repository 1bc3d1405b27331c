version: 1
target: {type: chessboard, cols: 8, rows: 6, square: 0.012}
cameras:
  C1: {width: 640, height: 480, K: [2160, 0, 320, 0, 2160, 240, 0, 0, 1], dist: [0, 0, 0, 0, 0]}
stations:
  - kuka: {x: 1000, y: 0, z: 900, a: 0, b: 0, c: 180}
    images: {C1: images/missing.png}
