#!/usr/bin/env bash
# The acceptance runs of the mesh optimiser (issue 8), through the real command line:
#   voxmesh phantom -> voxmesh mesh -> voxmesh_perturb_mesh -> voxmesh improve
#   -> voxmesh check and the independent referee (shared/tools/meshcheck).
#
# Usage: bench/improve_acceptance.sh BUILD_DIR [OUT_DIR] [SECTIONS...]
#   BUILD_DIR  a build with the targets voxmesh and voxmesh_perturb_mesh
#   OUT_DIR    work and result directory (default BUILD_DIR/acceptance); the table is
#              OUT_DIR/acceptance.md, every command run is in OUT_DIR/commands.log
#   SECTIONS   any of: tangled surface gmsh scale (default: all four)
# Environment: MESHCHECK (default ../shared/tools/meshcheck beside the repository),
#   PYTHON for it (default /usr/bin/python3), GMSH (default gmsh), SEED (default 1),
#   IMPROVE_OPTS (extra options for every
#   `voxmesh improve`, e.g. "--max-iterations 20"; recorded in the table).
#
# Sections:
#   tangled  hex and tet5 meshes of the 2 mm and 4 mm sphere phantoms, interior nodes moved
#            by up to 0.7 of the local mean edge, then `improve --fix-boundary`; targets:
#            0 inverted (corners and Gauss points), hex min SJ >= 0.3, tet min dihedral >= 15
#   surface  staircase hex and tet5 meshes of the 2 mm phantom improved with
#            `--surface phantom.nii.gz`: mean distance of surface and interface nodes from
#            the true radii (voxmesh check --sphere), against staircase and --shift 0.3;
#            target < 0.15 voxel, 0 inverted, hex min SJ >= 0.3
#   gmsh     two nested spheres meshed by `gmsh -3`, interior nodes moved by 0.7, then
#            `improve --fix-boundary`: positive volumes, min dihedral >= 15 (gmsh's own
#            minimum reported beside)
#   scale    hex mesh of the phantom at 1.5 mm (about 1 M elements), 7 % of the interior
#            nodes moved by 0.7 (about 1 % of the elements inverted), `improve --region bad`:
#            wall time and peak RSS (/usr/bin/time -v); aim < 30 s on 2 cores
set -uo pipefail

if [[ $# -lt 1 ]]; then
  sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
BUILD=$(cd "$1" && pwd) || exit 2
OUT=${2:-$BUILD/acceptance}
shift $(($# >= 2 ? 2 : 1))
SECTIONS=${*:-tangled surface gmsh scale}
HERE=$(cd "$(dirname "$0")" && pwd)
VOXMESH=$BUILD/apps/voxmesh
PERTURB=$BUILD/bench/voxmesh_perturb_mesh
MESHCHECK=$(realpath "${MESHCHECK:-$HERE/../../shared/tools/meshcheck}")
PYTHON=${PYTHON:-/usr/bin/python3}
GMSH=${GMSH:-gmsh}
SEED=${SEED:-1}
read -r -a EXTRA <<< "${IMPROVE_OPTS:-}"

for exe in "$VOXMESH" "$PERTURB"; do
  [[ -x $exe ]] || { echo "improve_acceptance: $exe not built" >&2; exit 2; }
done
command -v jq > /dev/null || { echo "improve_acceptance: jq is needed" >&2; exit 2; }
mkdir -p "$OUT" && cd "$OUT" || exit 2
LOG=$OUT/commands.log
TABLE=$OUT/acceptance.md
: > "$LOG"

# Runs a command, records it (relative to OUT) in the log, keeps its output in $1.log.
run() {
  local tag=$1
  shift
  echo "$*" | sed "s|$BUILD|\$BUILD|g; s|$OUT/||g" >> "$LOG"
  "$@" > "$tag.log" 2>&1
}
# jq on a file, "-" when missing or null.
jv() { jq -r "$2 // \"-\"" "$1" 2> /dev/null || echo "-"; }
fmt() { [[ $1 == - ]] && echo - || printf "%.${2:-3}f" "$1"; }
# meshcheck's verdict line (OK / FAIL) with its thresholds.
referee() {
  local tag=$1 mesh=$2
  shift 2
  run "$tag.meshcheck" "$PYTHON" "$MESHCHECK" "$mesh" "$@"
  local v
  v=$(grep -o '^meshcheck: [A-Z]*' "$tag.meshcheck.log" | awk '{print $2}')
  echo "${v:-error}"
}
# Iterations of all stages of an improve report, "untangle+shape".
iterations() {
  jq -r '[.stages[] | "\(.name[0:1])\(.iterations)"] | join(" ")' "$1" 2> /dev/null || echo -
}
# The optimiser's notes (restores, missed targets) of a report, as list lines for $NOTES.
NOTES=""
note() {
  local n
  n=$(jq -r '(.notes // [])[] | "  - '"$1"': " + .' "$2" 2> /dev/null)
  [[ -n $n ]] && NOTES+="$n"$'\n'
  return 0
}
flush_notes() {
  if [[ -n $NOTES ]]; then
    printf '\nOptimiser notes:\n%s' "$NOTES" >> "$TABLE"
    NOTES=""
  fi
  echo >> "$TABLE"
}
phantom() {  # voxel size -> sN.nii.gz
  [[ -f s$1.nii.gz ]] || run "phantom_$1" "$VOXMESH" phantom sphere4 --voxel "$1" -o "s$1.nii.gz"
}
mesh_of() {  # voxel element [extra...] -> name
  local vx=$1 el=$2 name=s$1_$2
  shift 2
  [[ $# -gt 0 ]] && name=${name}_shift
  [[ -f $name.vtu ]] || run "mesh_$name" "$VOXMESH" mesh "s$vx.nii.gz" -o "$name.vtu" --element "$el" "$@"
  echo "$name"
}

{
  echo "# Mesh optimiser acceptance ($(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores)"
  echo
  echo "voxmesh $(git -C "$HERE" describe --always --dirty 2> /dev/null); commands in commands.log"
  echo "(paths relative to the output directory, \$BUILD = the build directory)."
  [[ -n "${IMPROVE_OPTS:-}" ]] && echo "Every improve run with: ${IMPROVE_OPTS}"
  echo "Load average at start: $(cut -d' ' -f1-3 /proc/loadavg) (the machine is shared: seconds are wall time under that load)."
  echo
} > "$TABLE"

if [[ " $SECTIONS " == *" tangled "* ]]; then
  {
    echo "## Tangled phantom meshes: perturb 0.7, improve --fix-boundary"
    echo
    echo "Targets: 0 inverted elements (corners and Gauss points), hex min SJ >= 0.3, tet min dihedral >= 15 deg."
    echo
    echo "| mesh | elements | inverted in | improve exit | inverted out (cells / corners / Gauss) | min SJ out | min dihedral out | free nodes | iterations | improve s | wall s | meshcheck |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
  } >> "$TABLE"
  for vx in 4 2; do
    phantom "$vx"
    for el in hex tet5; do
      base=$(mesh_of "$vx" "$el")
      t=${base}_p07
      run "$t.perturb" "$PERTURB" "$base.vtu" "$t.vtu" --fraction 0.7 --seed "$SEED" --json "$t.perturb.json"
      start=$(date +%s.%N)
      run "$t.improve" "$VOXMESH" improve "$t.vtu" -o "${t}_fixed.vtu" --fix-boundary "${EXTRA[@]}" --json "$t.improve.json"
      rc=$?
      wall=$(echo "$(date +%s.%N) - $start" | bc)
      if [[ $el == hex ]]; then
        ref=$(referee "$t" "${t}_fixed.vtu" --min-scaled-jacobian 0.3)
      else
        ref=$(referee "$t" "${t}_fixed.vtu" --min-dihedral 15)
      fi
      j=$t.improve.json
      note "$vx mm $el" "$j"
      inv_in=$(jv "$t.perturb.json" .inverted_after)
      cells=$(jv "$t.perturb.json" .cells)
      pct=$(echo "scale=2; 100 * $inv_in / $cells" | bc)
      echo "| $vx mm $el | $cells | $inv_in ($pct %) | $rc | $(jv "$j" .after.inverted_cells) / $(jv "$j" .after.inverted_corners) / $(jv "$j" .after.inverted_gauss_points) | $(fmt "$(jv "$j" .after.scaled_jacobian.min)") | $(fmt "$(jv "$j" .after.min_dihedral_deg)" 2) | $(jv "$j" .free_nodes) | $(iterations "$j") | $(fmt "$(jv "$j" .seconds)" 1) | $(fmt "$wall" 1) | $ref |" >> "$TABLE"
    done
  done
  flush_notes
fi

if [[ " $SECTIONS " == *" surface "* ]]; then
  {
    echo "## Surface fitting: 2 mm phantom, improve --surface s2.nii.gz"
    echo
    echo "Mean distance of surface and interface nodes from the true radii (78 80 86 92 mm), voxels of 2 mm (voxmesh check --sphere). Target: < 0.15 voxel, 0 inverted, hex min SJ >= 0.3."
    echo
    echo "| element | mesh | mean dist (vox) | rms (vox) | max (vox) | inverted | min SJ | min dihedral | improve exit | iterations | improve s | meshcheck |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
  } >> "$TABLE"
  phantom 2
  for el in hex tet5; do
    stair=$(mesh_of 2 "$el")
    shifted=$(mesh_of 2 "$el" --shift 0.3)
    fitted=${stair}_surface
    run "$fitted.improve" "$VOXMESH" improve "$stair.vtu" -o "$fitted.vtu" --surface s2.nii.gz "${EXTRA[@]}" --json "$fitted.improve.json"
    rc=$?
    note "$el --surface" "$fitted.improve.json"
    for m in "$stair" "$shifted" "$fitted"; do
      run "$m.check" "$VOXMESH" check "$m.vtu" --sphere 78,80,86,92 --json "$m.check.json"
      c=$m.check.json
      j=-
      [[ $m == "$fitted" ]] && j=$fitted.improve.json
      if [[ $el == hex ]]; then
        sj=$(fmt "$(jq -r '[.quality.min_scaled_jacobian_corner, .quality.min_scaled_jacobian_gauss] | min' "$c")")
        dih=-
        ref=$(referee "$m" "$m.vtu" --min-scaled-jacobian 0.3)
      else
        sj=-
        dih=$(fmt "$(jv "$c" .quality.min_dihedral_deg)" 2)
        ref=$(referee "$m" "$m.vtu")
      fi
      kind=staircase
      [[ $m == "$shifted" ]] && kind="--shift 0.3"
      [[ $m == "$fitted" ]] && kind="staircase + improve --surface"
      vox() { fmt "$(echo "$(jv "$c" ".sphere_error_mm.$1") / 2" | bc -l)"; }
      if [[ $j == - ]]; then
        echo "| $el | $kind | $(vox mean) | $(vox rms) | $(vox max) | $(jv "$c" .quality.inverted) | $sj | $dih | - | - | - | $ref |" >> "$TABLE"
      else
        echo "| $el | $kind | $(vox mean) | $(vox rms) | $(vox max) | $(jv "$c" .quality.inverted) | $sj | $dih | $rc | $(iterations "$j") | $(fmt "$(jv "$j" .seconds)" 1) | $ref |" >> "$TABLE"
      fi
    done
  done
  flush_notes
fi

if [[ " $SECTIONS " == *" gmsh "* ]]; then
  cat > spheres.geo << 'EOF'
// Two nested spheres (radii 50 and 80 mm), one material each: a mesh voxmesh did not make.
SetFactory("OpenCASCADE");
Sphere(1) = {0, 0, 0, 50};
Sphere(2) = {0, 0, 0, 80};
BooleanFragments{ Volume{2}; Delete; }{ Volume{1}; Delete; }
Mesh.MeshSizeMin = 6;
Mesh.MeshSizeMax = 6;
Physical Volume(1) = {1};
Physical Volume(2) = {2};
EOF
  run gmsh "$GMSH" -3 spheres.geo -o spheres.msh
  run spheres.check "$VOXMESH" check spheres.msh --json spheres.check.json
  run spheres_p07.perturb "$PERTURB" spheres.msh spheres_p07.msh --fraction 0.7 --seed "$SEED" --json spheres_p07.perturb.json
  run spheres_p07.improve "$VOXMESH" improve spheres_p07.msh -o spheres_p07_fixed.msh --fix-boundary "${EXTRA[@]}" --json spheres_p07.improve.json
  rc=$?
  ref=$(referee spheres_p07 spheres_p07_fixed.msh --min-dihedral 15)
  run spheres_p07_fixed.check "$VOXMESH" check spheres_p07_fixed.msh --json spheres_p07_fixed.check.json
  # The unperturbed gmsh mesh improved too: what the optimiser makes of gmsh's own angles.
  run spheres.improve "$VOXMESH" improve spheres.msh -o spheres_fixed.msh --fix-boundary "${EXTRA[@]}" --json spheres.improve.json
  rc0=$?
  ref0=$(referee spheres spheres_fixed.msh --min-dihedral 15)
  j=spheres_p07.improve.json
  j0=spheres.improve.json
  {
    echo "## A mesh we did not make: gmsh -3 (two nested spheres, r = 50 / 80 mm, size 6 mm)"
    echo
    echo "gmsh's own mesh: $(jv spheres.check.json .quality.tets) tets, min dihedral $(fmt "$(jv spheres.check.json .quality.min_dihedral_deg)" 2) deg."
    echo
    echo "| input | inverted in | min dihedral in | improve exit | inverted out | min volume out (mm^3) | min dihedral out | iterations | improve s | meshcheck (>= 15 deg) |"
    echo "|---|---|---|---|---|---|---|---|---|---|"
    echo "| gmsh, perturbed 0.7 | $(jv "$j" .before.inverted_cells) | $(fmt "$(jv "$j" .before.min_dihedral_deg)" 2) | $rc | $(jv "$j" .after.inverted_cells) | $(fmt "$(jv spheres_p07_fixed.check.json .quality.min_cell_volume_mm3)" 2) | $(fmt "$(jv "$j" .after.min_dihedral_deg)" 2) | $(iterations "$j") | $(fmt "$(jv "$j" .seconds)" 1) | $ref |"
    echo "| gmsh as meshed | $(jv "$j0" .before.inverted_cells) | $(fmt "$(jv "$j0" .before.min_dihedral_deg)" 2) | $rc0 | $(jv "$j0" .after.inverted_cells) | - | $(fmt "$(jv "$j0" .after.min_dihedral_deg)" 2) | $(iterations "$j0") | $(fmt "$(jv "$j0" .seconds)" 1) | $ref0 |"
  } >> "$TABLE"
  note "gmsh perturbed" "$j"
  note "gmsh as meshed" "$j0"
  flush_notes
fi

if [[ " $SECTIONS " == *" scale "* ]]; then
  phantom 1.5
  base=$(mesh_of 1.5 hex)
  t=${base}_tangled
  run "$t.perturb" "$PERTURB" "$base.vtu" "$t.vtu" --fraction 0.7 --nodes 0.07 --seed "$SEED" --json "$t.perturb.json"
  run "$t.improve" /usr/bin/time -v "$VOXMESH" improve "$t.vtu" -o "${t}_fixed.vtu" --fix-boundary --region bad "${EXTRA[@]}" --json "$t.improve.json"
  rc=$?
  ref=$(referee "$t" "${t}_fixed.vtu" --min-scaled-jacobian 0.3)
  j=$t.improve.json
  wall=$(grep 'Elapsed (wall clock)' "$t.improve.log" | awk '{print $NF}')
  rss=$(grep 'Maximum resident set size' "$t.improve.log" | awk '{printf "%.0f", $NF / 1024}')
  {
    echo "## Scale: 1.5 mm phantom hex, 7 % of interior nodes moved by 0.7, improve --region bad"
    echo
    echo "| elements | inverted in | improve exit | inverted out | min SJ out | free nodes | problem cells | iterations | improve s (report) | wall (time -v) | peak RSS MiB | meshcheck |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
    echo "| $(jv "$t.perturb.json" .cells) | $(jv "$t.perturb.json" .inverted_after) | $rc | $(jv "$j" .after.inverted_cells) | $(fmt "$(jv "$j" .after.scaled_jacobian.min)") | $(jv "$j" .free_nodes) | $(jv "$j" .problem_cells) | $(iterations "$j") | $(fmt "$(jv "$j" .seconds)" 1) | $wall | $rss | $ref |"
  } >> "$TABLE"
  note scale "$j"
  flush_notes
fi

{
  echo "Iterations: u = untangle, s = shape, p = project stage (as the report's stages list them)."
  echo "Exit: 0 targets met, 4 finished with a target missed."
} >> "$TABLE"
cat "$TABLE"
