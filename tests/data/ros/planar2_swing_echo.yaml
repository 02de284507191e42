header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: ''
joint_names:
- joint_2
- joint_1
points:
- positions:
  - 1.6
  - -1.2
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 0
- positions:
  - 1.5999931497776225
  - -1.1999938708536622
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 10000000
- positions:
  - 1.5999457866365205
  - -1.1999514933063604
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 20000000
- positions:
  - 1.5998190043545846
  - -1.199838056527786
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 30000000
- positions:
  - 1.5995756263461653
  - -1.1996202972570953
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 40000000
- positions:
  - 1.599180180226245
  - -1.199266477044535
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 50000000
- positions:
  - 1.5985988723746059
  - -1.1987463594930683
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 60000000
- positions:
  - 1.5977995625
  - -1.1980311875
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 70000000
- positions:
  - 1.5967517382043197
  - -1.1970936604986018
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 80000000
- positions:
  - 1.5954264895467662
  - -1.1959079116997382
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 90000000
- positions:
  - 1.5937964836080205
  - -1.194449485333492
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 100000000
- positions:
  - 1.591835939054412
  - -1.1926953138907894
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 110000000
- positions:
  - 1.5895206007020886
  - -1.1906236953650264
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 120000000
- positions:
  - 1.5868277140811864
  - -1.188214270493693
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 130000000
- positions:
  - 1.583736
  - -1.185448
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 140000000
- positions:
  - 1.580225629109151
  - -1.1823071418345035
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 150000000
- positions:
  - 1.5762781964657584
  - -1.178775228416731
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 160000000
- positions:
  - 1.5718766960976083
  - -1.1748370438768072
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 170000000
- positions:
  - 1.5670054955673232
  - -1.1704786012970785
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 180000000
- positions:
  - 1.5616503105365325
  - -1.1656871199537395
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 190000000
- positions:
  - 1.555798179330041
  - -1.1604510025584578
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 200000000
- positions:
  - 1.5494374375000002
  - -1.1547598125
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 210000000
- positions:
  - 1.5425576923900757
  - -1.148604251085857
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 220000000
- positions:
  - 1.5351497976996193
  - -1.1419761347838697
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 230000000
- positions:
  - 1.5272058280478373
  - -1.1348683724638544
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 240000000
- positions:
  - 1.5187190535379604
  - -1.1272749426392277
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 250000000
- positions:
  - 1.5096839143214138
  - -1.1191908707086333
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 260000000
- positions:
  - 1.500095995161986
  - -1.1106122061975663
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 270000000
- positions:
  - 1.489952
  - -1.1015359999999998
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 280000000
- positions:
  - 1.4792497265164815
  - -1.0919602816200096
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 290000000
- positions:
  - 1.4679880406973285
  - -1.081884036413399
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 300000000
- positions:
  - 1.4561668513974833
  - -1.071307182829327
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 310000000
- positions:
  - 1.443787084905099
  - -1.0602305496519306
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 320000000
- positions:
  - 1.430850659505712
  - -1.0486558532419528
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 330000000
- positions:
  - 1.4173604600464094
  - -1.0365856747783662
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 340000000
- positions:
  - 1.4033203125
  - -1.0240234375
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 350000000
- positions:
  - 1.3887349585291844
  - -1.0109733839471648
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 360000000
- positions:
  - 1.373610030050723
  - -0.9974405532032784
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 370000000
- positions:
  - 1.3579520237996072
  - -0.9834307581364907
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 380000000
- positions:
  - 1.3417682758932292
  - -0.9689505626413102
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 390000000
- positions:
  - 1.3250669363955494
  - -0.9540072588802283
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 400000000
- positions:
  - 1.3078569438812697
  - -0.9386088445253467
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 410000000
- positions:
  - 1.290148
  - -0.9227639999999999
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 420000000
- positions:
  - 1.2719505440404297
  - -0.9064820657203843
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 430000000
- positions:
  - 1.2532757274944961
  - -0.8897730193371807
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 440000000
- positions:
  - 1.2341353886215565
  - -0.872647452977182
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 450000000
- positions:
  - 1.2145420270125542
  - -0.8551165504849167
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 460000000
- positions:
  - 1.1945087781541917
  - -0.8371920646642768
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 470000000
- positions:
  - 1.1740493879930982
  - -0.8188862945201403
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 480000000
- positions:
  - 1.1531781875
  - -0.8002120625
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 490000000
- positions:
  - 1.1319100672338906
  - -0.7811826917355863
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 500000000
- positions:
  - 1.1102604519061998
  - -0.7618119832844945
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 510000000
- positions:
  - 1.0882452749449634
  - -0.7421141933718094
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 520000000
- positions:
  - 1.0658809530589932
  - -0.7221040106317307
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 530000000
- positions:
  - 1.0431843608020466
  - -0.7017965333491996
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 540000000
- positions:
  - 1.0201728051369965
  - -0.6812072467015231
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 550000000
- positions:
  - 0.9968639999999996
  - -0.6603519999999996
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 560000000
- positions:
  - 0.9732760408646696
  - -0.6392469839315463
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 570000000
- positions:
  - 0.9494273793062417
  - -0.6179087078003214
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 580000000
- positions:
  - 0.9253367975657465
  - -0.596353976769352
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 590000000
- positions:
  - 0.9010233831141785
  - -0.5745998691021597
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 600000000
- positions:
  - 0.8765065032166658
  - -0.5526637134043851
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 610000000
- positions:
  - 0.851805779496638
  - -0.5305630658654129
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 620000000
- positions:
  - 0.8269410624999998
  - -0.5083156874999997
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 630000000
- positions:
  - 0.8019324062592966
  - -0.48593952138989693
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 640000000
- positions:
  - 0.7768000428578865
  - -0.4634526699254774
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 650000000
- positions:
  - 0.7515643569941096
  - -0.4408733720473612
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 660000000
- positions:
  - 0.7262458605454569
  - -0.4182199804880403
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 670000000
- positions:
  - 0.700865167132742
  - -0.395510939013506
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 680000000
- positions:
  - 0.6754429666842684
  - -0.37276475966487166
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 690000000
- positions:
  - 0.6499999999999996
  - -0.34999999999999964
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 700000000
- positions:
  - 0.6245570333157314
  - -0.3272352403351281
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 710000000
- positions:
  - 0.5991348328672574
  - -0.3044890609864934
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 720000000
- positions:
  - 0.5737541394545425
  - -0.2817800195119591
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 730000000
- positions:
  - 0.5484356430058903
  - -0.25912662795263874
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 740000000
- positions:
  - 0.5231999571421135
  - -0.23654733007452255
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 750000000
- positions:
  - 0.4980675937407031
  - -0.2140604786101028
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 760000000
- positions:
  - 0.4730589374999994
  - -0.19168431249999962
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 770000000
- positions:
  - 0.448194220503362
  - -0.16943693413458694
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 780000000
- positions:
  - 0.4234934967833346
  - -0.14733628659561515
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 790000000
- positions:
  - 0.3989766168858211
  - -0.12540013089783986
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 800000000
- positions:
  - 0.37466320243425355
  - -0.10364602323064798
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 810000000
- positions:
  - 0.3505726206937587
  - -0.08209129219967881
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 820000000
- positions:
  - 0.3267239591353299
  - -0.06075301606845307
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 830000000
- positions:
  - 0.30313599999999985
  - -0.039647999999999906
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 840000000
- positions:
  - 0.2798271948630029
  - -0.018792753298476184
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 850000000
- positions:
  - 0.25681563919795325
  - 0.0017965333491996027
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 860000000
- positions:
  - 0.23411904694100594
  - 0.02210401063173162
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 870000000
- positions:
  - 0.2117547250550358
  - 0.042114193371810105
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 880000000
- positions:
  - 0.18973954809380045
  - 0.06181198328449433
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 890000000
- positions:
  - 0.1680899327661094
  - 0.08118269173558645
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 900000000
- positions:
  - 0.14682181250000137
  - 0.10021206249999892
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 910000000
- positions:
  - 0.1259506120069016
  - 0.11888629452014055
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 920000000
- positions:
  - 0.10549122184580861
  - 0.13719206466427636
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 930000000
- positions:
  - 0.08545797298744628
  - 0.15511655048491657
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 940000000
- positions:
  - 0.06586461137844313
  - 0.17264745297718243
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 950000000
- positions:
  - 0.04672427250550326
  - 0.18977301933718138
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 960000000
- positions:
  - 0.028049455959570535
  - 0.2064820657203843
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 970000000
- positions:
  - 0.009852000000000638
  - 0.22276399999999952
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 980000000
- positions:
  - -0.007856943881269673
  - 0.23860884452534648
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 990000000
- positions:
  - -0.0250669363955498
  - 0.2540072588802287
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 0
- positions:
  - -0.04176827589322962
  - 0.2689505626413107
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 10000000
- positions:
  - -0.05795202379960673
  - 0.2834307581364903
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 20000000
- positions:
  - -0.07361003005072342
  - 0.2974405532032789
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 30000000
- positions:
  - -0.08873495852918478
  - 0.31097338394716534
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 40000000
- positions:
  - -0.10332031249999996
  - 0.32402343749999996
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 50000000
- positions:
  - -0.11736046004640888
  - 0.33658567477836576
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 60000000
- positions:
  - -0.13085065950571195
  - 0.3486558532419528
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 70000000
- positions:
  - -0.14378708490509884
  - 0.36023054965193047
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 80000000
- positions:
  - -0.15616685139748387
  - 0.3713071828293275
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 90000000
- positions:
  - -0.16798804069732753
  - 0.3818840364133984
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 100000000
- positions:
  - -0.17924972651648163
  - 0.39196028162000984
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 110000000
- positions:
  - -0.18995200000000168
  - 0.40153600000000167
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 120000000
- positions:
  - -0.2000959951619874
  - 0.41061220619756766
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 130000000
- positions:
  - -0.20968391432141242
  - 0.41919087070863226
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 140000000
- positions:
  - -0.21871905353796128
  - 0.4272749426392286
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 150000000
- positions:
  - -0.22720582804783684
  - 0.434868372463854
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 160000000
- positions:
  - -0.2351497976996202
  - 0.44197613478387066
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 170000000
- positions:
  - -0.2425576923900763
  - 0.44860425108585766
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 180000000
- positions:
  - -0.24943743750000102
  - 0.45475981250000075
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 190000000
- positions:
  - -0.2557981793300419
  - 0.4604510025584585
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 200000000
- positions:
  - -0.26165031053653176
  - 0.4656871199537389
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 210000000
- positions:
  - -0.267005495567322
  - 0.4704786012970774
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 220000000
- positions:
  - -0.2718766960976089
  - 0.4748370438768079
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 230000000
- positions:
  - -0.27627819646576124
  - 0.4787752284167337
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 240000000
- positions:
  - -0.28022562910915316
  - 0.4823071418345053
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 250000000
- positions:
  - -0.2837360000000031
  - 0.48544800000000277
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 260000000
- positions:
  - -0.2868277140811859
  - 0.4882142704936925
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 270000000
- positions:
  - -0.28952060070208896
  - 0.4906236953650269
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 280000000
- positions:
  - -0.2918359390544114
  - 0.49269531389078924
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 290000000
- positions:
  - -0.29379648360801935
  - 0.4944494853334911
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 300000000
- positions:
  - -0.29542648954676554
  - 0.4959079116997376
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 310000000
- positions:
  - -0.29675173820431877
  - 0.49709366049860093
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 320000000
- positions:
  - -0.29779956250000184
  - 0.49803118750000164
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 330000000
- positions:
  - -0.29859887237460647
  - 0.4987463594930688
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 340000000
- positions:
  - -0.2991801802262477
  - 0.4992664770445374
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 350000000
- positions:
  - -0.2995756263461655
  - 0.49962029725709556
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 360000000
- positions:
  - -0.2998190043545852
  - 0.4998380565277867
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 370000000
- positions:
  - -0.2999457866365187
  - 0.4999514933063587
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 380000000
- positions:
  - -0.2999931497776205
  - 0.4999938708536604
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 390000000
- positions:
  - -0.30000000000000004
  - 0.5
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 400000000
---
