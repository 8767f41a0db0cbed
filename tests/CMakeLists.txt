# End-to-end tests of the command-line tools on tiny inputs.
set(RUN_CLI ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.sh)
set(DATA ${PROJECT_SOURCE_DIR})
set(WORK ${PROJECT_BINARY_DIR}/cli_test_work)
set(MESH $<TARGET_FILE:handtrack-mesh>)
set(RENDER $<TARGET_FILE:handtrack-render>)
set(SAMPLE $<TARGET_FILE:handtrack-sample-poses>)
set(GENERATE $<TARGET_FILE:handtrack-generate>)
set(BENCH $<TARGET_FILE:handtrack-make-benchmark>)

# cli_test(NAME EXPECT REGEX COMMAND...) registers cli/NAME.
function(cli_test name expect regex)
  add_test(NAME cli/${name}
    COMMAND ${RUN_CLI} ${expect} "${regex}" ${WORK}/${name} -- ${ARGN})
  set_tests_properties(cli/${name} PROPERTIES TIMEOUT 120
    ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA}")
endfunction()

file(WRITE ${PROJECT_BINARY_DIR}/cli_test_inputs/bad_pose.json
  "{\"format\": \"handtrack.pose\", \"version\": 1, \"pose\": {\"index_pip_flex\": 1.0}}\n")
file(WRITE ${PROJECT_BINARY_DIR}/cli_test_inputs/truncated_pose.json
  "{\"format\": \"handtrack.pose\", \"version\": 1, \"pose\": {\"transl")
set(INPUTS ${PROJECT_BINARY_DIR}/cli_test_inputs)

cli_test(mesh_help ok "--shape" ${MESH} --help)
cli_test(mesh_coarse ok "triangles" ${MESH} --shape child --voxel-size 0.002
  --output ${WORK}/mesh_coarse/child.glb)
cli_test(mesh_unknown_shape fail "unknown hand shape 'octopus'.*adult_medium"
  ${MESH} --shape octopus --output ${WORK}/mesh_unknown_shape/x.glb)
cli_test(mesh_bad_option fail "adaptivity" ${MESH} --adaptivity 3
  --output ${WORK}/mesh_bad_option/x.glb)

cli_test(render_help ok "--pose" ${RENDER} --help)
cli_test(render_demo ok "rendered 4 pose" ${RENDER} --pose ${DATA}/configs/poses/demo.json
  --labels --backend cpu --output-dir ${WORK}/render_demo)
cli_test(render_roi ok "rendered 4 pose" ${RENDER} --pose ${DATA}/configs/poses/demo.json
  --box 180,60,308,188 --size 64 --backend cpu --output-dir ${WORK}/render_roi)
cli_test(render_wrong_pose fail "bad_pose.json.*unknown pose parameter 'index_pip_flex'"
  ${RENDER} --pose ${INPUTS}/bad_pose.json --output-dir ${WORK}/render_wrong_pose)
cli_test(render_truncated_pose fail "truncated_pose.json.*invalid JSON"
  ${RENDER} --pose ${INPUTS}/truncated_pose.json --output-dir ${WORK}/render_truncated_pose)
cli_test(render_missing_pose fail "not found.*nope.json"
  ${RENDER} --pose ${WORK}/nope.json --output-dir ${WORK}/render_missing_pose)
cli_test(render_missing_mesh fail "hand mesh not found.*missing.glb"
  ${RENDER} --pose ${DATA}/configs/poses/demo.json --hand ${WORK}/missing.glb
  --output-dir ${WORK}/render_missing_mesh)
cli_test(render_unknown_camera fail "unknown camera 'kinect_v9'.*kinect_v2"
  ${RENDER} --pose ${DATA}/configs/poses/demo.json --camera kinect_v9
  --output-dir ${WORK}/render_unknown_camera)
cli_test(render_rig_absent_bones fail "mixamorig:"
  ${RENDER} --pose ${DATA}/configs/poses/demo.json
  --hand ${DATA}/models/hands/adult_medium.glb --rig-map ${CMAKE_CURRENT_SOURCE_DIR}/data/absent_bones_rig.yaml
  --output-dir ${WORK}/render_rig_absent_bones)
cli_test(render_unknown_backend fail "unknown render backend 'vulkan'"
  ${RENDER} --pose ${DATA}/configs/poses/demo.json --backend vulkan
  --output-dir ${WORK}/render_unknown_backend)

cli_test(sample_prior ok "wrote 5 poses" ${SAMPLE} --count 5 --output ${WORK}/sample_prior/p.json)
cli_test(sample_protopose_sheet ok "rendered 4 pose" sh -c
  "${SAMPLE} --protopose pinching --count 4 --output ${WORK}/sample_protopose_sheet/p.json && ${RENDER} --pose ${WORK}/sample_protopose_sheet/p.json --backend cpu --sheet ${WORK}/sample_protopose_sheet/sheet.png --output-dir ${WORK}/sample_protopose_sheet/r && test -s ${WORK}/sample_protopose_sheet/sheet.png")
cli_test(sample_unknown_protopose fail "unknown proto-pose 'fist'.*closed"
  ${SAMPLE} --protopose fist --output ${WORK}/sample_unknown_protopose/p.json)
cli_test(sample_bad_range fail "far_depth" ${SAMPLE} --near 2 --far 1
  --output ${WORK}/sample_bad_range/p.json)
cli_test(sample_bad_count fail "count must be positive" ${SAMPLE} --count -3
  --output ${WORK}/sample_bad_count/p.json)
cli_test(render_noise ok "rendered 4 pose" ${RENDER} --pose ${DATA}/configs/poses/demo.json
  --noise camera --camera vga_structured_light --backend cpu --output-dir ${WORK}/render_noise)
cli_test(render_bad_noise fail "--noise must be none or camera" ${RENDER}
  --pose ${DATA}/configs/poses/demo.json --noise gaussian --output-dir ${WORK}/render_bad_noise)

cli_test(generate_small ok "40 samples" ${GENERATE} --count 40 --roi-size 32 --quiet
  --output ${WORK}/generate_small/train.h5)
# h5py (Debian's python3-h5py, for the system python) reads the schema.
cli_test(generate_h5py ok "schema ok" sh -c
  "${GENERATE} --count 30 --roi-size 32 --quiet --output ${WORK}/generate_h5py/t.h5 && /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/check_training_set.py ${WORK}/generate_h5py/t.h5 30 32")
cli_test(generate_shards_merge ok "merged 2 shards" sh -c
  "${GENERATE} --count 20 --roi-size 16 --quiet --shard 0/2 --output ${WORK}/generate_shards_merge/a.h5 && ${GENERATE} --count 20 --roi-size 16 --quiet --shard 1/2 --output ${WORK}/generate_shards_merge/b.h5 && ${GENERATE} merge --output ${WORK}/generate_shards_merge/m.h5 ${WORK}/generate_shards_merge/b.h5 ${WORK}/generate_shards_merge/a.h5")
# Shape-varied data: two random hands, their seeds in the stored config.
cli_test(generate_shapes ok "first_seed" sh -c
  "${GENERATE} --count 12 --roi-size 16 --shapes 2 --shape-seed 7 --quiet --output ${WORK}/generate_shapes/t.h5 && cat ${WORK}/generate_shapes/t.json")
cli_test(generate_bad_shapes fail "--shapes must be in" ${GENERATE} --count 4 --shapes -1
  --output ${WORK}/generate_bad_shapes/t.h5)
cli_test(generate_bad_shape_scale fail "scale range" ${GENERATE} --count 4 --shapes 2
  --scale-min 1.2 --scale-max 0.8 --output ${WORK}/generate_bad_shape_scale/t.h5)
cli_test(generate_unknown_camera fail "unknown camera 'kinect_v7'" ${GENERATE}
  --count 4 --camera kinect_v7 --output ${WORK}/generate_unknown_camera/t.h5)
cli_test(generate_negative_count fail "count must be >= 0" ${GENERATE}
  --count -4 --output ${WORK}/generate_negative_count/t.h5)
cli_test(generate_near_far fail "far_depth" ${GENERATE} --count 4 --near 3 --far 1
  --output ${WORK}/generate_near_far/t.h5)
# Byte for byte the same file whenever it is written (HDF5 keeps no object
# times), and the same from two shards merged (issue 21).
set(GB ${WORK}/generate_bytes)
cli_test(generate_bytes_identical ok "byte-identical" sh -c
  "mkdir -p ${GB} && ${GENERATE} --count 20 --roi-size 16 --quiet --output ${GB}/s1.h5 && sleep 1.1 && \
   ${GENERATE} --count 20 --roi-size 16 --quiet --output ${GB}/s2.h5 && \
   ${GENERATE} --count 20 --roi-size 16 --quiet --shard 0/2 --output ${GB}/a.h5 && \
   ${GENERATE} --count 20 --roi-size 16 --quiet --shard 1/2 --output ${GB}/b.h5 && \
   ${GENERATE} merge --output ${GB}/m.h5 ${GB}/a.h5 ${GB}/b.h5 > /dev/null && \
   cmp ${GB}/s1.h5 ${GB}/s2.h5 && cmp ${GB}/s1.h5 ${GB}/m.h5 && echo byte-identical")
cli_test(generate_bad_shard fail "--shard must be K/N" ${GENERATE} --count 4 --shard 3/2
  --output ${WORK}/generate_bad_shard/t.h5)
cli_test(generate_merge_gap fail "missing" sh -c
  "${GENERATE} --count 20 --roi-size 16 --quiet --shard 1/2 --output ${WORK}/generate_merge_gap/b.h5 && rm -f ${WORK}/generate_merge_gap/b.json && mkdir -p ${WORK}/generate_merge_gap.in && mv ${WORK}/generate_merge_gap/b.h5 ${WORK}/generate_merge_gap.in/ && ${GENERATE} merge --output ${WORK}/generate_merge_gap/m.h5 ${WORK}/generate_merge_gap.in/b.h5")

cli_test(benchmark_synthetic ok "wrote 8 frames" ${BENCH} synthetic --count 8 --quiet
  --output ${WORK}/benchmark_synthetic/synthetic)
cli_test(benchmark_bad_split fail "split must be validation or test" ${BENCH} synthetic
  --count 8 --split train --output ${WORK}/benchmark_bad_split/s)
cli_test(benchmark_unknown_kind fail "unknown benchmark 'handpaint'" ${BENCH} handpaint)
cli_test(benchmark_fingerpaint ok "2 subjects x 3 sequences x 4 frames" ${BENCH} fingerpaint
  --frames 4 --subjects child,slender --quiet --output ${WORK}/benchmark_fingerpaint/fp)
cli_test(benchmark_fingerpaint_unknown_subject fail "subject 'octopus'" ${BENCH} fingerpaint
  --frames 4 --subjects octopus --output ${WORK}/benchmark_fingerpaint_unknown_subject/fp)

# Reinitializer tools. A fixture makes tiny training sets (32x32 RoIs, near
# hands) and a layer-1 part shared by the tests below.
set(TRAIN $<TARGET_FILE:handtrack-train>)
set(RBENCH $<TARGET_FILE:handtrack-bench>)
set(RI ${PROJECT_BINARY_DIR}/cli_reinit_inputs)
add_test(NAME cli/reinit_inputs COMMAND sh -c
  "rm -rf ${RI} && mkdir -p ${RI} && \
   ${GENERATE} --count 300 --roi-size 32 --far 1.5 --quiet --output ${RI}/train.h5 && \
   ${GENERATE} --count 40 --seed 2 --roi-size 32 --far 1.5 --quiet --output ${RI}/val.h5 && \
   ${GENERATE} --count 8 --seed 3 --roi-size 32 --far 1.5 --full-frames --quiet --output ${RI}/frames.h5 && \
   ${TRAIN} --stage layer1 --ferns 10 --bits 6 --data ${RI}/train.h5 --quiet --output ${RI}/l1.h5 && \
   head -c 3000 ${RI}/l1.h5 > ${RI}/l1_truncated.h5 && cp ${RI}/l1.h5 ${RI}/l1_v2.h5 && \
   /usr/bin/python3 -c \"import h5py,sys; f=h5py.File(sys.argv[1],'r+'); f.attrs['version']=2\" ${RI}/l1_v2.h5")
set_tests_properties(cli/reinit_inputs PROPERTIES FIXTURES_SETUP reinit TIMEOUT 300
  ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA}")
function(reinit_test name expect regex)
  cli_test(${name} ${expect} "${regex}" ${ARGN})
  set_tests_properties(cli/${name} PROPERTIES FIXTURES_REQUIRED reinit)
endfunction()

set(P ${WORK}/train_pipeline)
reinit_test(train_pipeline ok "best of 20 within 30 deg and 5 cm" sh -c
  "${TRAIN} --stage segmenter --data ${RI}/frames.h5 --trees 2 --depth 8 --quiet --output ${P}/seg.h5 && \
   ${TRAIN} --stage layer2 --bins 0-63 --width 16 --depth 6 --data ${RI}/train.h5 --quiet --output ${P}/a.h5 && \
   ${TRAIN} --stage layer2 --bins 64-127 --width 16 --depth 6 --data ${RI}/train.h5 --quiet --output ${P}/b.h5 && \
   ${TRAIN} --stage bundle --output ${P}/reinit.h5 ${P}/seg.h5 ${RI}/l1.h5 ${P}/a.h5 ${P}/b.h5 && \
   ${RBENCH} reinit --model ${RI}/l1.h5 --model ${P}/reinit.h5 --data ${RI}/val.h5 --samples 20 --csv ${P}/table.csv && \
   test -s ${P}/table.csv")
reinit_test(train_help ok "--stage" ${TRAIN} --help)
reinit_test(train_bad_bins fail "--bins must be A-B with 0 <= A <= B < 128" ${TRAIN}
  --stage layer2 --bins 100-200 --data ${RI}/train.h5 --output ${WORK}/train_bad_bins/l2.h5)
reinit_test(train_bad_stage fail "--stage must be segmenter, layer1, layer2 or bundle" ${TRAIN}
  --stage layer3 --data ${RI}/train.h5 --output ${WORK}/train_bad_stage/m.h5)
set(CNN ${WORK}/train_cnn)
reinit_test(train_cnn ok "^cnn replaced$" sh -c
  "${TRAIN} --stage layer1 --model cnn --cnn-channels 4,8 --cnn-hidden 16 --epochs 2 --data ${RI}/train.h5 --quiet --output ${CNN}/cnn.h5 && \
   ${RBENCH} reinit --model ${CNN}/cnn.h5 --data ${RI}/val.h5 && \
   ${TRAIN} --stage bundle --replace --output ${CNN}/m.h5 ${RI}/l1.h5 ${CNN}/cnn.h5 2>&1 | grep 'the parts lack the segmenter' && \
   test ! -e ${CNN}/m.h5 && echo cnn replaced")
reinit_test(train_cnn_random_turns ok "trained in" ${TRAIN} --stage layer1 --model cnn
  --cnn-channels 4,8 --cnn-hidden 16 --epochs 1 --random-turns 4 --data ${RI}/train.h5
  --quiet --output ${WORK}/train_cnn_random_turns/cnn.h5)
reinit_test(train_random_turns_not_cnn fail "--random-turns is for --stage layer1 --model cnn"
  ${TRAIN} --stage layer1 --model forest --random-turns 4 --data ${RI}/train.h5
  --output ${WORK}/train_random_turns_not_cnn/m.h5)
reinit_test(train_random_turns_bad fail "--random-turns must be 1, 2 or 4, got 3" ${TRAIN}
  --stage layer1 --model cnn --random-turns 3 --data ${RI}/train.h5
  --output ${WORK}/train_random_turns_bad/m.h5)
reinit_test(train_bad_model fail "layer-1 model must be ferns, forest, jungle or cnn" ${TRAIN}
  --stage layer1 --model svm --data ${RI}/train.h5 --output ${WORK}/train_bad_model/m.h5)
reinit_test(train_no_frames fail "train.h5: has no full frames" ${TRAIN}
  --stage segmenter --data ${RI}/train.h5 --output ${WORK}/train_no_frames/s.h5)
reinit_test(train_missing_data fail "not found.*absent.h5" ${TRAIN}
  --stage layer1 --data ${RI}/absent.h5 --output ${WORK}/train_missing_data/m.h5)
reinit_test(train_bundle_incomplete fail "the parts lack the segmenter, 128 layer-2 bins" ${TRAIN}
  --stage bundle --output ${WORK}/train_bundle_incomplete/m.h5 ${RI}/l1.h5)
reinit_test(train_bundle_twice fail "a second layer 1" ${TRAIN}
  --stage bundle --output ${WORK}/train_bundle_twice/m.h5 ${RI}/l1.h5 ${RI}/l1.h5)
reinit_test(bench_truncated_model fail "l1_truncated.h5.*(truncated|not an HDF5)" ${RBENCH} reinit
  --model ${RI}/l1_truncated.h5 --data ${RI}/val.h5)
reinit_test(bench_newer_model fail "l1_v2.h5: unsupported handtrack.reinitializer version 2" ${RBENCH} reinit
  --model ${RI}/l1_v2.h5 --data ${RI}/val.h5)
reinit_test(bench_not_a_model fail "train.h5.*expected handtrack.reinitializer" ${RBENCH} reinit
  --model ${RI}/train.h5 --data ${RI}/val.h5)
reinit_test(bench_unknown fail "unknown or missing benchmark" ${RBENCH} fit)
reinit_test(bench_segmenter ok "foreground pixels correct" ${RBENCH} segmenter
  --model ${DATA}/models/reinit/default.h5 --data ${RI}/frames.h5)
reinit_test(bench_segmenter_missing fail "l1.h5: has no segmenter" ${RBENCH} segmenter
  --model ${RI}/l1.h5 --data ${RI}/frames.h5)
reinit_test(bench_segmenter_no_frames fail "val.h5: has no full frames" ${RBENCH} segmenter
  --model ${DATA}/models/reinit/default.h5 --data ${RI}/val.h5)

# handtrack-track. A fixture makes a tiny FINGERPAINT sequence (adult_medium,
# 4 frames per sequence), folders with a wrong-size frame and a truncated
# PNG, and 3 full frames in HDF5; the tests track with a small swarm.
set(TRACK $<TARGET_FILE:handtrack-track>)
set(TI ${PROJECT_BINARY_DIR}/cli_track_inputs)
set(SEQ ${TI}/fp/adult_medium/combined)
# Strings, for sh -c (a list would join with ';'): a small swarm, CPU.
set(CHECK_TRACK "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/check_track_output.py")
set(FAST "--particles 32 --generations 9 --backend cpu --quiet")
set(FAST_TRACK --particles 32 --generations 9 --backend cpu --quiet)
add_test(NAME cli/track_inputs COMMAND sh -c
  "rm -rf ${TI} && mkdir -p ${TI}/wrong_size ${TI}/truncated && \
   ${BENCH} fingerpaint --frames 4 --subjects adult_medium --quiet --output ${TI}/fp && \
   cp ${SEQ}/depth/*.png ${TI}/wrong_size/ && cp ${SEQ}/depth/*.png ${TI}/truncated/ && \
   ${RENDER} --pose ${DATA}/configs/poses/demo.json --box 0,0,320,320 --size 240 --backend cpu --output-dir ${TI}/small && \
   cp ${TI}/small/pose_0000.png ${TI}/wrong_size/000002_small.png && \
   mkdir -p ${TI}/no_hand && cp ${TI}/small/pose_0000.png ${TI}/no_hand/000000.png && \
   head -c 400 ${SEQ}/depth/000001.png > ${TI}/truncated/000001.png && \
   ${GENERATE} --count 3 --seed 5 --full-frames --quiet --output ${TI}/frames.h5")
set_tests_properties(cli/track_inputs PROPERTIES FIXTURES_SETUP track TIMEOUT 300
  ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA}")
function(track_test name expect regex)
  cli_test(${name} ${expect} "${regex}" ${ARGN})
  set_tests_properties(cli/${name} PROPERTIES FIXTURES_REQUIRED track)
endfunction()

cli_test(track_help ok "--start-pose" ${TRACK} --help)
track_test(track_sequence ok "track output ok: 4 frames" sh -c
  "${TRACK} --input ${SEQ} ${FAST} --out ${WORK}/track_sequence/poses.jsonl --overlay ${WORK}/track_sequence/overlay && \
   test -s ${WORK}/track_sequence/poses.config.json && test -s ${WORK}/track_sequence/overlay/000003.png && \
   ${CHECK_TRACK} ${WORK}/track_sequence/poses.jsonl 4")
set(S ${WORK}/track_summary)
track_test(track_summary ok "mean ms per frame: roi [0-9.]+, reinit [0-9.]+, fit [0-9.]+, total [0-9.]+; [0-9.]+ fps" sh -c
  "${TRACK} --input ${SEQ}/depth --first 1 --count 2 ${FAST} --start-pose ${DATA}/configs/poses/demo.json --out ${S}/p.jsonl > ${S}/summary.txt &&    cat ${S}/summary.txt && grep -q 'tracked 2 frames' ${S}/summary.txt && ${CHECK_TRACK} ${S}/p.jsonl 2 &&    grep -q '\"id\":\"000001\"' ${S}/p.jsonl")
track_test(track_missing_input fail "input not found: .*/absent_frames" ${TRACK}
  --input ${TI}/absent_frames ${FAST_TRACK} --out ${WORK}/track_missing_input/p.jsonl)
track_test(track_truncated_frame fail "truncated/000001.png" ${TRACK}
  --input ${TI}/truncated ${FAST_TRACK} --out ${WORK}/track_truncated_frame/p.jsonl
  --overlay ${WORK}/track_truncated_frame/overlay)
track_test(track_wrong_size_frame ok "track output ok: 5 frames" sh -c
  "${TRACK} --input ${TI}/wrong_size ${FAST} --out ${WORK}/track_wrong_size_frame/p.jsonl && \
   ${CHECK_TRACK} ${WORK}/track_wrong_size_frame/p.jsonl 5 3 240x240")
track_test(track_hdf5 ok "track output ok: 3 frames" sh -c
  "${TRACK} --input ${TI}/frames.h5 ${FAST} --format hdf5 --out ${WORK}/track_hdf5/p.h5 && \
   ${CHECK_TRACK} ${WORK}/track_hdf5/p.h5 3")
# The installed package (docs/embedding.md): install into a fresh prefix,
# build examples/embed against it, track as handtrack-track does.
# (Not in sanitized builds: the example is built without the sanitizers
# its libraries would need.)
if(NOT HANDTRACK_SANITIZE)
  add_test(NAME install/embed COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh
    ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${WORK}/install_embed ${SEQ})
  set_tests_properties(install/embed PROPERTIES FIXTURES_REQUIRED track TIMEOUT 600
    PASS_REGULAR_EXPRESSION "examples/embed tracks 4 frames as handtrack-track does")
endif()

# The Python module (docs/embedding.md): the same poses as handtrack-track,
# bad frames, a second tracker on another thread.
if(TARGET handtrack_python)
  set(PW ${WORK}/python_module)
  track_test(python_module ok "python module ok: 4 frames" sh -c
    "mkdir -p ${PW} && ${TRACK} --input ${SEQ} ${FAST} --out ${PW}/tool.jsonl && \
     PYTHONPATH=${PROJECT_BINARY_DIR}/python /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py ${SEQ} ${PW}/tool.jsonl")
elseif(NOT HANDTRACK_SANITIZE)
  message(WARNING "pybind11 not found: cli/python_module is not built or run")
endif()

# Public dataset layouts (docs/datasets.md): the fixture's sequence written
# in each layout and tracked from it gives the poses tracked from ours.
set(CONVERT $<TARGET_FILE:handtrack-convert>)
set(DS ${WORK}/track_datasets)
set(SAME_FRAMES "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/same_poses.py --ignore id")
set(CONV_TRACK "--quiet > /dev/null && ${TRACK} --camera kinect_v2 ${FAST}")
track_test(track_dataset_layouts ok "same poses: 4 frames in 5 outputs" sh -c
  "rm -rf ${DS} && ${TRACK} --input ${SEQ} ${FAST} --out ${DS}/ours.jsonl && \
   ${CONVERT} --from handtrack --to nyu -i ${SEQ} -o ${DS}/nyu ${CONV_TRACK} --dataset nyu --input ${DS}/nyu --out ${DS}/nyu.jsonl && \
   ${CONVERT} --from handtrack --to icvl -i ${SEQ} -o ${DS}/icvl ${CONV_TRACK} --dataset icvl --input ${DS}/icvl --out ${DS}/icvl.jsonl && \
   ${CONVERT} --from handtrack --to msra -i ${SEQ} -o ${DS}/msra ${CONV_TRACK} --dataset msra --input ${DS}/msra --out ${DS}/msra.jsonl && \
   ${CONVERT} --from handtrack --to hands2017 -i ${SEQ} -o ${DS}/h17 ${CONV_TRACK} --dataset hands2017 --input ${DS}/h17 --out ${DS}/h17.jsonl && \
   ${CONVERT} --from handtrack --to fpha -i ${SEQ} -o ${DS}/fpha ${CONV_TRACK} --dataset fpha --input ${DS}/fpha --out ${DS}/fpha.jsonl && \
   ${SAME_FRAMES} ${DS}/ours.jsonl ${DS}/nyu.jsonl ${DS}/icvl.jsonl ${DS}/msra.jsonl ${DS}/h17.jsonl ${DS}/fpha.jsonl")
set(DJ ${WORK}/track_dataset_joints)
track_test(track_dataset_joints ok "track output ok: 4 frames" sh -c
  "${TRACK} --input ${SEQ} ${FAST} --joints icvl --out ${DJ}/p.jsonl && \
   ${CHECK_TRACK} ${DJ}/p.jsonl 4 --joints 16")
set(DB ${WORK}/bench_dataset)
track_test(bench_dataset ok "fitted_offsets +icvl, 2 frames" sh -c
  "rm -rf ${DB} && ${CONVERT} --from handtrack --to icvl -i ${SEQ} -o ${DB}/icvl --quiet > /dev/null && \
   ${RBENCH} dataset --dataset icvl -i ${DB}/icvl --camera kinect_v2 --fit-offsets 2 --fit-max-error 1000 ${FAST} -o ${DB}/r && \
   test -s ${DB}/r/curves.csv && test -s ${DB}/r/per_joint.csv && test -s ${DB}/r/joint_map_fitted.yaml && \
   grep -q palm ${DB}/r/per_joint.csv && \
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py ${DB}/r && \
   test -s ${DB}/r/dataset_max_error.png && test -s ${DB}/r/dataset_per_joint.png")
set(DN ${WORK}/bench_dataset_ours_in_nyu)
track_test(bench_dataset_ours_in_nyu ok "^15 ${DN}/r/per_joint.csv" sh -c
  "${RBENCH} dataset --dataset handtrack -i ${SEQ} --joints nyu --eval-joints nyu14 ${FAST} -o ${DN}/r && \
   grep -q 'scored_in.: .nyu' ${DN}/r/config.json && wc -l ${DN}/r/per_joint.csv")
track_test(track_kinect_without_nyu fail "--kinect needs --dataset nyu" ${TRACK} --dataset icvl
  --kinect 2 --input ${SEQ} ${FAST_TRACK} --out ${WORK}/track_kinect_without_nyu/p.jsonl)
cli_test(convert_help ok "--from" ${CONVERT} --help)
cli_test(convert_unknown_layout fail "unknown dataset layout 'bighand' \\(known: handtrack, nyu" ${CONVERT}
  --from handtrack --to bighand -i ${WORK} -o ${WORK}/convert_unknown_layout/out)
set(CI ${WORK}/convert_icvl_input)
track_test(convert_icvl_to_msra fail "cannot convert joints of the icvl convention into msra" sh -c
  "rm -rf ${CI} && ${CONVERT} --from handtrack --to icvl -i ${SEQ} -o ${CI} --quiet > /dev/null && \
   ${CONVERT} --from icvl --to msra -i ${CI} --camera kinect_v2 -o ${WORK}/convert_icvl_to_msra/msra")
track_test(track_dataset_empty fail "no frames in the msra layout" ${TRACK} --dataset msra
  --input ${SEQ} ${FAST_TRACK} --out ${WORK}/track_dataset_empty/p.jsonl)
track_test(track_dataset_unknown fail "--dataset: unknown dataset layout 'nyu2'" ${TRACK} --dataset nyu2
  --input ${SEQ} ${FAST_TRACK} --out ${WORK}/track_dataset_unknown/p.jsonl)
set(NA ${WORK}/no_annotations_input)
track_test(bench_dataset_no_annotations fail "has no annotations to score against" sh -c
  "mkdir -p ${NA}/images && cp ${SEQ}/depth/000000.png ${NA}/images/image_D00000001.png && \
   ${RBENCH} dataset --dataset hands2017 -i ${NA} --camera kinect_v2 ${FAST} -o ${WORK}/bench_dataset_no_annotations/r")
cli_test(track_bad_roi_size fail "--roi-size 128 does not match" ${TRACK}
  --input ${SEQ} --roi-size 128 --out ${WORK}/track_bad_roi_size/p.jsonl)
cli_test(track_bad_format fail "--format must be jsonl, hdf5 or auto" ${TRACK}
  --input ${SEQ} --format xml --out ${WORK}/track_bad_format/p.jsonl)
cli_test(track_bad_social fail "--social must be >= 0, got -1" ${TRACK}
  --input ${SEQ} --social -1 --out ${WORK}/track_bad_social/p.jsonl)
# The run's config.json takes the same tracker options back: a run with
# non-default options, then one with only --config, gives the same poses.
set(SAME_POSES "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/same_poses.py")
set(C ${WORK}/track_config_round_trip)
track_test(track_config_round_trip ok "same poses: 4 frames" sh -c
  "${TRACK} --input ${SEQ} --particles 24 --generations 6 --social 0.7 --no-swarm-per-bin \
     --seed 3 --backend cpu --quiet --out ${C}/a.jsonl && \
   grep -q '\"social\": 0.7' ${C}/a.config.json && \
   grep -q '\"particles\": 24' ${C}/a.config.json && \
   ${TRACK} --input ${SEQ} --config ${C}/a.config.json --quiet --out ${C}/b.jsonl && \
   ${SAME_POSES} ${C}/a.jsonl ${C}/b.jsonl")
file(WRITE ${PROJECT_BINARY_DIR}/cli_test_inputs/bad_tracker.json
  "{\"fitter\": {\"pso\": {\"particle\": 10}}}\n")
cli_test(track_config_unknown_option fail
  "bad_tracker.json: unknown option 'fitter.pso.particle'" ${TRACK}
  --input ${SEQ} --config ${PROJECT_BINARY_DIR}/cli_test_inputs/bad_tracker.json
  --out ${WORK}/track_config_unknown_option/p.jsonl)
file(WRITE ${PROJECT_BINARY_DIR}/cli_test_inputs/zero_particles.json
  "{\"tracker\": {\"fitter\": {\"pso\": {\"particles\": 0}}}}\n")
cli_test(track_config_invalid fail
  "zero_particles.json: tracker options: .*particles" ${TRACK}
  --input ${SEQ} --config ${PROJECT_BINARY_DIR}/cli_test_inputs/zero_particles.json
  --out ${WORK}/track_config_invalid/p.jsonl)

# handtrack-calibrate: a short calibration whose hand --hand accepts, and
# bad input (missing frames, no hand in any frame, an unwritable output)
# rejected with nothing left behind.
set(CALIBRATE $<TARGET_FILE:handtrack-calibrate>)
set(CAL_FAST "--particles 24 --generations 6 --backend cpu --quiet --samples 3 --rounds 1")
set(CAL_FAST_LIST --particles 24 --generations 6 --backend cpu --quiet --samples 3 --rounds 1)
set(C ${WORK}/calibrate_sequence)
track_test(calibrate_sequence ok "track output ok: 4 frames" sh -c
  "${CALIBRATE} --input ${SEQ} ${CAL_FAST} --out ${C}/me.yaml &&    grep -q 'format: handtrack.calibrated_hand' ${C}/me.yaml && test -s ${C}/me.glb &&    ${TRACK} --input ${SEQ} ${FAST} --hand ${C}/me.yaml --out ${C}/p.jsonl &&    ${CHECK_TRACK} ${C}/p.jsonl 4")
track_test(calibrate_missing_input fail "input not found: .*/absent_frames" ${CALIBRATE}
  --input ${TI}/absent_frames ${CAL_FAST_LIST} --out ${WORK}/calibrate_missing_input/me.yaml)
track_test(calibrate_no_hand fail "no hand found in any frame" ${CALIBRATE}
  --input ${TI}/no_hand ${CAL_FAST_LIST} --out ${WORK}/calibrate_no_hand/me.yaml)
track_test(calibrate_unwritable fail "calibrate_unwritable/dir.*(directory|folder)" sh -c
  "mkdir -p ${WORK}/calibrate_unwritable/dir.yaml && \
   ${CALIBRATE} --input ${SEQ} ${CAL_FAST} --out ${WORK}/calibrate_unwritable/dir.yaml || \
   (rmdir ${WORK}/calibrate_unwritable/dir.yaml && exit 1)")
set(C ${WORK}/track_calibrate_online)
track_test(track_calibrate_online ok "track output ok: 4 frames" sh -c
  "${TRACK} --input ${SEQ} ${FAST} --calibrate online --calibrate-frames 4 --out ${C}/p.jsonl > ${C}/log.txt && \
   grep -q 'calibrated on 4 of the first 4 frames' ${C}/log.txt && \
   grep -q '\"calibration\"' ${C}/p.config.json && ${CHECK_TRACK} ${C}/p.jsonl 4")
cli_test(track_bad_calibrate fail "--calibrate must be off or online" ${TRACK}
  --input ${SEQ} --calibrate sometimes --out ${WORK}/track_bad_calibrate/p.jsonl)
track_test(calibrate_bad_out fail "--out must name a .yaml file" ${CALIBRATE}
  --input ${SEQ} ${CAL_FAST_LIST} --out ${WORK}/calibrate_bad_out/me.json)

# handtrack-bench synthetic on a 6-frame SYNTHETIC set.
set(SI ${PROJECT_BINARY_DIR}/cli_synthetic_inputs)
add_test(NAME cli/synthetic_inputs COMMAND sh -c
  "rm -rf ${SI} && mkdir -p ${SI}/exists && \
   ${BENCH} synthetic --count 6 --quiet --output ${SI}/syn && \
   cp -r ${SI}/syn ${SI}/missing && rm ${SI}/missing/frames/000003.png && \
   mkdir -p ${SI}/fake && echo '{\"format\": \"handtrack.benchmark\", \"kind\": \"fingerpaint\"}' > ${SI}/fake/manifest.json")
set_tests_properties(cli/synthetic_inputs PROPERTIES FIXTURES_SETUP synthetic TIMEOUT 120
  ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA}")
function(synthetic_test name expect regex)
  cli_test(${name} ${expect} "${regex}" ${ARGN})
  set_tests_properties(cli/${name} PROPERTIES FIXTURES_REQUIRED synthetic)
endfunction()
set(SW ${WORK}/synthetic_quick)
synthetic_test(synthetic_quick ok "full +6 frames: .*of frames with mean joint error" sh -c
  "${RBENCH} synthetic --input ${SI}/syn --out ${SW}/res --quick --backend cpu --quiet && \
   test -f ${SW}/res/full/curves.csv && test -f ${SW}/res/results.json && \
   test -f ${SW}/res/config.json && test ! -e ${SW}/res.partial && \
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py ${SW}/res && \
   test -s ${SW}/res/synthetic_average.png && test -s ${SW}/res/synthetic_worst_case.png")
set(SR ${WORK}/synthetic_resume)
synthetic_test(synthetic_resume ok "resuming full: 3 of 6 frames done" sh -c
  "${RBENCH} synthetic --input ${SI}/syn --out ${SR}/a --quick --backend cpu --quiet && \
   cp -r ${SR}/a ${SR}/b.partial && rm ${SR}/b.partial/results.json && \
   head -n 4 ${SR}/a/full/joint_errors.csv > ${SR}/b.partial/full/joint_errors.csv && \
   printf '5,0.01' >> ${SR}/b.partial/full/joint_errors.csv && \
   ${RBENCH} synthetic --input ${SI}/syn --out ${SR}/b --quick --backend cpu --resume && \
   cmp ${SR}/a/full/curves.csv ${SR}/b/full/curves.csv")
synthetic_test(synthetic_ablate_optimizer ok "refine_icp +6 frames" ${RBENCH}
  synthetic --input ${SI}/syn --out ${WORK}/synthetic_ablate_optimizer/res --ablate optimizer
  --quick --backend cpu --quiet)
synthetic_test(synthetic_ablate_reinit ok "no_reinit +6 frames" sh -c
  "${RBENCH} synthetic --input ${SI}/syn --out ${WORK}/synthetic_ablate_reinit/res --ablate reinit \
     --quick --backend cpu --quiet && \
   test -s ${WORK}/synthetic_ablate_reinit/res/random_L1/curves.csv && \
   test -s ${WORK}/synthetic_ablate_reinit/res/random_R/curves.csv && \
   test -s ${WORK}/synthetic_ablate_reinit/res/random_T/curves.csv && \
   test -s ${WORK}/synthetic_ablate_reinit/res/random_P/curves.csv && \
   test -s ${WORK}/synthetic_ablate_reinit/res/no_reinit/curves.csv && \
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py ${WORK}/synthetic_ablate_reinit/res && \
   test -s ${WORK}/synthetic_ablate_reinit/res/synthetic_average.png")
# Convergence: one row per generation, a figure, and a resume that lost a
# frame's per-generation row computes that frame again.
set(SC ${WORK}/synthetic_convergence)
synthetic_test(synthetic_convergence ok "resuming full: 3 of 6 frames done" sh -c
  "${RBENCH} synthetic --input ${SI}/syn --out ${SC}/a --ablate convergence --quick --backend cpu --quiet && \
   test $(wc -l < ${SC}/a/full/convergence.csv) -eq 11 && \
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py ${SC}/a && \
   test -s ${SC}/a/synthetic_convergence.png && \
   cp -r ${SC}/a ${SC}/b.partial && rm ${SC}/b.partial/results.json && \
   head -n 4 ${SC}/a/full/generation_errors.csv > ${SC}/b.partial/full/generation_errors.csv && \
   ${RBENCH} synthetic --input ${SI}/syn --out ${SC}/b --ablate convergence --quick --backend cpu --resume && \
   cmp ${SC}/a/full/convergence.csv ${SC}/b/full/convergence.csv")
synthetic_test(synthetic_missing_frame fail "000003.png is missing" ${RBENCH}
  synthetic --input ${SI}/missing --out ${WORK}/synthetic_missing_frame/res --quick --quiet)
synthetic_test(synthetic_out_exists fail "exists.*exists; choose another --out" ${RBENCH}
  synthetic --input ${SI}/syn --out ${SI}/exists --quick --quiet)
synthetic_test(synthetic_not_a_benchmark fail "not a SYNTHETIC benchmark" ${RBENCH}
  synthetic --input ${SI}/fake --out ${WORK}/synthetic_not_a_benchmark/res --quick --quiet)
synthetic_test(synthetic_bad_ablate fail "--ablate must be none, reinit, particles, optimizer or convergence" ${RBENCH}
  synthetic --input ${SI}/syn --out ${WORK}/synthetic_bad_ablate/res --ablate colour --quick --quiet)
# config.json holds every tracker option ("tracker"): a run with --config
# <first>/config.json gives the same per-frame results (without timings),
# the true pose's energy included (a number wherever a hand was found).
set(SG ${WORK}/synthetic_config_rerun)
synthetic_test(synthetic_config_rerun ok "full +6 frames" sh -c
  "${RBENCH} synthetic --input ${SI}/syn --out ${SG}/a --quick --backend cpu --no-fill-holes \
     --particles 20 --seed 7 --quiet && \
   ${RBENCH} synthetic --input ${SI}/syn --out ${SG}/b --quick --config ${SG}/a/config.json --quiet && \
   cmp ${SG}/a/full/joint_errors.csv ${SG}/b/full/joint_errors.csv && \
   cut -d, -f1-8,12 ${SG}/a/full/per_frame.csv > ${SG}/a.csv && \
   cut -d, -f1-8,12 ${SG}/b/full/per_frame.csv > ${SG}/b.csv && cmp ${SG}/a.csv ${SG}/b.csv && \
   head -n 1 ${SG}/a.csv | grep -q ',truth_energy$' && \
   awk -F, 'NR > 1 && $3 == 1 && !($9 ~ /^[0-9.]+(e[-+][0-9]+)?$/) { bad = 1 } END { exit bad }' ${SG}/a.csv")
file(WRITE ${PROJECT_BINARY_DIR}/cli_test_inputs/unknown_tracker_option.json
  "{\"tracker\": {\"fitter\": {\"swarms\": 3}}}\n")
synthetic_test(synthetic_config_unknown_option fail
  "unknown_tracker_option.json: unknown option 'tracker.fitter.swarms'" ${RBENCH}
  synthetic --input ${SI}/syn --out ${WORK}/synthetic_config_unknown_option/res --quick --quiet
  --config ${INPUTS}/unknown_tracker_option.json)

# handtrack-bench fingerpaint on a 3-frame FINGERPAINT set of one subject.
set(FI ${PROJECT_BINARY_DIR}/cli_fingerpaint_inputs)
add_test(NAME cli/fingerpaint_inputs COMMAND sh -c
  "rm -rf ${FI} && mkdir -p ${FI} && \
   ${BENCH} fingerpaint --frames 3 --subjects adult_medium --quiet --output ${FI}/fp && \
   cp -r ${FI}/fp ${FI}/missing && rm ${FI}/missing/adult_medium/poses/labels/000001.png && \
   cp -r ${FI}/fp ${FI}/small && \
   ${RENDER} --pose ${DATA}/configs/poses/demo.json --box 0,0,320,320 --size 240 --labels --backend cpu --output-dir ${FI}/render && \
   cp ${FI}/render/pose_0000_labels.png ${FI}/small/adult_medium/global/labels/000002.png")
set_tests_properties(cli/fingerpaint_inputs PROPERTIES FIXTURES_SETUP fingerpaint TIMEOUT 120
  ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA}")
function(fingerpaint_test name expect regex)
  cli_test(${name} ${expect} "${regex}" ${ARGN})
  set_tests_properties(cli/${name} PROPERTIES FIXTURES_REQUIRED fingerpaint)
endfunction()
set(FW ${WORK}/fingerpaint_quick)
fingerpaint_test(fingerpaint_quick ok "adult_medium +combined +3 frames: mean label accuracy" sh -c
  "${RBENCH} fingerpaint --input ${FI}/fp --out ${FW}/res --quick --backend cpu --quiet && \
   test -f ${FW}/res/adult_medium/global/per_frame.csv && test -f ${FW}/res/curves.csv && \
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py ${FW}/res && \
   test -s ${FW}/res/fingerpaint_global.png")
set(FR ${WORK}/fingerpaint_resume)
fingerpaint_test(fingerpaint_resume ok "adult_medium +poses +3 frames" sh -c
  "${RBENCH} fingerpaint --input ${FI}/fp --out ${FR}/a --quick --backend cpu --quiet && \
   cp -r ${FR}/a ${FR}/b.partial && rm ${FR}/b.partial/results.json ${FR}/b.partial/adult_medium/combined/done && \
   ${RBENCH} fingerpaint --input ${FI}/fp --out ${FR}/b --quick --backend cpu --quiet --resume && \
   cmp ${FR}/a/curves.csv ${FR}/b/curves.csv")
fingerpaint_test(fingerpaint_missing_labels fail "labels/000001.png is missing" ${RBENCH}
  fingerpaint --input ${FI}/missing --out ${WORK}/fingerpaint_missing_labels/res --quick --quiet)
fingerpaint_test(fingerpaint_wrong_size_labels fail "000002.png: labels are 240x240, the depth frame 512x424" ${RBENCH}
  fingerpaint --input ${FI}/small --out ${WORK}/fingerpaint_wrong_size_labels/res.d --quick --backend cpu --quiet)
# handtrack-bench foreign on a 3-frame foreign set: one random hand and one
# sphere-mesh hand. The sized run scales the given hand to the truth's size,
# so its size error is exactly 0.
set(GI ${PROJECT_BINARY_DIR}/cli_foreign_inputs)
add_test(NAME cli/foreign_inputs COMMAND sh -c
  "rm -rf ${GI} && mkdir -p ${GI} && \
   ${BENCH} foreign --frames 3 --shapes 1 --sphere-mesh 0.16 --quiet --output ${GI}/f")
set_tests_properties(cli/foreign_inputs PROPERTIES FIXTURES_SETUP foreign TIMEOUT 120
  ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA}")
function(foreign_test name expect regex)
  cli_test(${name} ${expect} "${regex}" ${ARGN})
  set_tests_properties(cli/${name} PROPERTIES FIXTURES_REQUIRED foreign)
endfunction()
foreign_test(foreign_sized ok "sphere_160 +combined +sized size \\+0\\.0% from the truth" sh -c
  "${RBENCH} foreign --input ${GI}/f --out ${WORK}/foreign_sized/res --modes given,sized \
     --sequences combined --particles 16 --generations 4 --backend cpu --quiet && \
   grep -q '\"hand\": \"sized\"' ${WORK}/foreign_sized/res/results.json && \
   test -s ${WORK}/foreign_sized/res/summary.md")
foreign_test(foreign_seeds ok "random_15001 +combined +adult_medium s2 +mean joint error" sh -c
  "${RBENCH} foreign --input ${GI}/f --out ${WORK}/foreign_seeds/res --modes given --seeds 1,2 \
     --subjects random_15001 --sequences combined --particles 16 --generations 4 --backend cpu --quiet && \
   test $(grep -c '\"seed\": 2' ${WORK}/foreign_seeds/res/results.json) -eq 1")
foreign_test(foreign_bad_seeds fail "--seeds: 'two' is not a non-negative integer" ${RBENCH} foreign
  --input ${GI}/f --out ${WORK}/foreign_bad_seeds/res --seeds 1,two)
foreign_test(foreign_bad_mode fail "--modes: 'guessed' is not given, true, calibrated or sized"
  ${RBENCH} foreign --input ${GI}/f --out ${WORK}/foreign_bad_mode/res --modes given,guessed)
foreign_test(foreign_unknown_subject fail "--subjects: 'octopus' is not in" ${RBENCH} foreign
  --input ${GI}/f --out ${WORK}/foreign_unknown_subject/res --subjects octopus)
cli_test(bench_speed ok "cpu +16 +4 " sh -c
  "${RBENCH} speed --frames 3 --settings 16x4,8x3 --backends cpu --csv ${WORK}/bench_speed/speed.csv && \
   test -s ${WORK}/bench_speed/speed.csv")
# --tracker-hand: the sequence rendered with one mesh, tracked with another.
cli_test(bench_track_tracker_hand ok "adult_medium \\(tracked as adult_small\\) at" ${RBENCH}
  track --frames 2 --particles 8 --generations 2 --backend cpu --tracker-hand adult_small)
cli_test(bench_track_bad_tracker_hand fail "hand mesh not found: .*/absent.glb" ${RBENCH}
  track --frames 2 --backend cpu --tracker-hand ${WORK}/absent.glb)
cli_test(bench_speed_bad_settings fail "--settings: '100by30' is not PARTICLESxGENERATIONS" ${RBENCH}
  speed --settings 100by30)

# Fault tests (tests/faults.sh, docs/reliability.md): bad labels, a full
# disk (ulimit -f with SIGXFSZ ignored), kill -9 and SIGTERM, input =
# output, existing folders, leftovers, bounded memory, clear messages.
set(FAULTS ${CMAKE_CURRENT_SOURCE_DIR}/faults.sh)
foreach(case bad_proto_pose_layer2 bad_rotation_bin_bench
    disk_full_train_layer1 disk_full_train_bundle disk_full_track_hdf5
    disk_full_render disk_full_make_benchmark disk_full_generate_resume
    damaged_partial_kept make_benchmark_existing_dir track_overlay_over_file
    input_is_output read_only_targets render_bad_sheet_columns
    track_out_is_directory kill_track_train_render
    kill_leaves_nothing_for_good kill_generate_resumes render_memory_bounded
    huge_counts_refused messages convert_faults)
  add_test(NAME fault/${case} COMMAND ${FAULTS} ${case})
  set_tests_properties(fault/${case} PROPERTIES TIMEOUT 300
    FIXTURES_REQUIRED reinit
    ENVIRONMENT "HANDTRACK_DATA_DIR=${DATA};BIN=$<TARGET_FILE_DIR:handtrack-train>;WORK=${PROJECT_BINARY_DIR}/fault_test_work;RI=${RI}")
endforeach()
