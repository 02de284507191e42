joint_trajectory:
  header:
    seq: 0
    stamp:
      secs: 0
      nsecs: 0
    frame_id: world
  joint_names:
  - joint_1
  - joint_2
  points:
  - positions:
    - -1.2
    - 1.6
    velocities:
    - 0.0
    - -0.0
    accelerations:
    - 0.0
    - -0.0
    effort: []
    time_from_start:
      secs: 0
      nsecs: 0
  - positions:
    - -1.1999671354334893
    - 1.5999632690139
    velocities:
    - 0.005582203363291894
    - -0.006238933170738
    accelerations:
    - 0.628055989502773
    - -0.7019449294442758
    effort: []
    time_from_start:
      secs: 0
      nsecs: 17550461
  - positions:
    - -1.1980864204394295
    - 1.5978612934323038
    velocities:
    - 0.08068924547458883
    - -0.090182097883364
    accelerations:
    - 2.206686519850213
    - -2.4662966986561203
    effort: []
    time_from_start:
      secs: 0
      nsecs: 69321792
  - positions:
    - -1.18138654136608
    - 1.5791967227032662
    velocities:
    - 0.3440642701444671
    - -0.38454241957322793
    accelerations:
    - 3.9541757844939416
    - -4.419372935610876
    effort: []
    time_from_start:
      secs: 0
      nsecs: 152717962
  - positions:
    - -1.1161961702994245
    - 1.5063368962170038
    velocities:
    - 0.8506967537057185
    - -0.9507787247299208
    accelerations:
    - 4.958379601901708
    - -5.541718378596028
    effort: []
    time_from_start:
      secs: 0
      nsecs: 263557139
  - positions:
    - -0.9596176964972335
    - 1.3313374254969081
    velocities:
    - 1.5002419193493832
    - -1.6767409686846049
    accelerations:
    - 4.582231773996717
    - -5.121317865055154
    effort: []
    time_from_start:
      secs: 0
      nsecs: 396281383
  - positions:
    - -0.6931097498599947
    - 1.0334756027847
    velocities:
    - 2.0568952508196925
    - -2.2988829273867157
    accelerations:
    - 2.7516930820514958
    - -3.0754216799399074
    effort: []
    time_from_start:
      secs: 0
      nsecs: 544235346
  - positions:
    - -0.3500000000000002
    - 0.6500000000000002
    velocities:
    - 2.2767857142857144
    - -2.5446428571428577
    accelerations:
    - -1.5407176668267482e-15
    - 1.7219785688063658e-15
    effort: []
    time_from_start:
      secs: 0
      nsecs: 700000000
  - positions:
    - -0.006890250140004994
    - 0.26652439721529975
    velocities:
    - 2.0568952508196925
    - -2.2988829273867157
    accelerations:
    - -2.751693082051499
    - 3.075421679939911
    effort: []
    time_from_start:
      secs: 0
      nsecs: 855764654
  - positions:
    - 0.25961769649723476
    - -0.03133742549690943
    velocities:
    - 1.5002419193493826
    - -1.6767409686846042
    accelerations:
    - -4.582231773996718
    - 5.121317865055157
    effort: []
    time_from_start:
      secs: 1
      nsecs: 3718617
  - positions:
    - 0.41619617029942524
    - -0.20633689621700468
    velocities:
    - 0.8506967537057143
    - -0.9507787247299161
    accelerations:
    - -4.958379601901697
    - 5.5417183785960145
    effort: []
    time_from_start:
      secs: 1
      nsecs: 136442861
  - positions:
    - 0.4813865413660827
    - -0.279196722703269
    velocities:
    - 0.3440642701444612
    - -0.38454241957322144
    accelerations:
    - -3.9541757844939376
    - 4.4193729356108715
    effort: []
    time_from_start:
      secs: 1
      nsecs: 247282038
  - positions:
    - 0.4980864204394315
    - -0.2978612934323057
    velocities:
    - 0.08068924547458549
    - -0.09018209788336026
    accelerations:
    - -2.2066865198502135
    - 2.4662966986561212
    effort: []
    time_from_start:
      secs: 1
      nsecs: 330678208
  - positions:
    - 0.4999671354334865
    - -0.2999632690138967
    velocities:
    - 0.005582203363297923
    - -0.006238933170744738
    accelerations:
    - -0.628055989502781
    - 0.7019449294442848
    effort: []
    time_from_start:
      secs: 1
      nsecs: 382449539
  - positions:
    - 0.5
    - -0.30000000000000004
    velocities:
    - 0.0
    - -0.0
    accelerations:
    - 0.0
    - -0.0
    effort: []
    time_from_start:
      secs: 1
      nsecs: 400000000
multi_dof_joint_trajectory:
  header:
    seq: 0
    stamp:
      secs: 0
      nsecs: 0
    frame_id: ''
  joint_names: []
  points: []
