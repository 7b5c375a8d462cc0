# One scene per scene type, each run by `segflux predict` as a ctest test (labels
# regression, answer) with short settings, its stdout checked by a regular
# expression, its profile.csv by tests/cli/check_profile (what is checked: see
# there) and its key numbers by its answer file <example>.answer.toml
# (tests/cli/check_answer.cpp; regenerate: cmake --build build --target regenerate_answers):
#   plane_shear_vertical    large grains enriched at the top (R = 4, pressure gradient)
#   plane_shear_horizontal  enriched at the bottom (towards high |tau|; needs G)
#   chute                   enriched at the top: phi (F + G tan(theta)) ≈ 1.4 > 1 at 22 deg (DEM law)
#   chute_paper             the same with the paper's law: 0.96 < 1, enriched at the bottom
#   vertical_chute          enriched at both walls over the central plug, symmetric
#   profile                 enriched at the top (a user profile with vertical gravity)
# Uses segflux_cli_case() and check_profile from tests/cli (added before examples/).
set(dir ${CMAKE_CURRENT_SOURCE_DIR})
set(check $<TARGET_FILE:check_profile>)
set(num "[0-9.e+-]+")
segflux_cli_case(example.plane_shear_vertical regression RC 0
  ARGS predict|${dir}/plane_shear_vertical.toml|-o|out
  REGEX "\\(plane_shear\\), 80 cells.*steady: c_bottom = ${num}, c_top = ${num}, regions = 1.*transient \\(implicit, t = 2 s\\)"
  THEN ${check}|out/profile.csv|top
  ANSWER ${dir}/plane_shear_vertical.answer.toml|out/summary.toml|profile=out/profile.csv)
segflux_cli_case(example.plane_shear_horizontal regression RC 0
  ARGS predict|${dir}/plane_shear_horizontal.toml|-o|out
  REGEX "\\(plane_shear\\), 80 cells.*steady: c_bottom = ${num}, c_top = 1,.*isolated cell"
  THEN ${check}|out/profile.csv|bottom
  ANSWER ${dir}/plane_shear_horizontal.answer.toml|out/summary.toml|profile=out/profile.csv)
segflux_cli_case(example.chute regression RC 0
  ARGS predict|${dir}/chute.toml|-o|out
  REGEX "\\(chute\\), 60 cells.*steady: c_bottom = ${num}, c_top = ${num}, regions = 1"
  THEN ${check}|out/profile.csv|top
  ANSWER ${dir}/chute.answer.toml|out/summary.toml|profile=out/profile.csv)
segflux_cli_case(example.chute_paper regression RC 0
  ARGS predict|${dir}/chute_paper.toml|-o|out
  REGEX "\\(chute\\), 60 cells.*GFP 2016.*steady: c_bottom = ${num}, c_top = ${num}, regions = 1"
  THEN ${check}|out/profile.csv|bottom
  ANSWER ${dir}/chute_paper.answer.toml|out/summary.toml|profile=out/profile.csv)
segflux_cli_case(example.vertical_chute regression RC 0
  ARGS predict|${dir}/vertical_chute.toml|-o|out
  REGEX "\\(vertical_chute\\), 120 cells.*steady: c_bottom = ${num}, c_top = ${num}, regions = 2"
  THEN ${check}|out/profile.csv|walls
  ANSWER ${dir}/vertical_chute.answer.toml|out/summary.toml|profile=out/profile.csv)
segflux_cli_case(example.profile regression RC 0
  ARGS predict|${dir}/profile.toml|-o|out
  REGEX "\\(profile\\), 60 cells.*steady: c_bottom = ${num}, c_top = ${num}, regions = 1"
  THEN ${check}|out/profile.csv|top
  ANSWER ${dir}/profile.answer.toml|out/summary.toml|profile=out/profile.csv)
