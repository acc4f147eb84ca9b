// The open ends of a template: planes where its solid is cut off rather than ending
// anatomically. A bone's shaft is cut where the source image ended (the femur at its top,
// the tibia at its bottom), and a patient's image ends elsewhere: a fit measures the
// patient's length past the mapped end and moves the cut there (fit_structure.h), so the
// mesh covers what the patient's label covers. Menisci and cartilage have none.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/frame.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {

struct OpenEnd {
  std::string key;   // the template key that holds it: "shaft.cut_top", "shaft.cut_bottom"
  double level = 0;  // local z of the cut plane (mm)
  // +1: the structure goes on towards local +z past the cut (the femur's shaft upwards);
  // -1: towards -z (the tibia's downwards).
  double direction = 1;
  // Local point of the shaft's axis at `level`, the section's half-axes there and the
  // larger one (mm).
  Eigen::Vector3d center_local = Eigen::Vector3d::Zero();
  std::array<double, 2> radii{0, 0};
  double radius = 0;
  Frame frame;  // the template's (local -> world)
  // The axis point `distance` mm back inside the structure from the cut, local and world.
  Eigen::Vector3d axis_local(double distance) const;
  Eigen::Vector3d axis_world(double distance) const { return frame.to_world(axis_local(distance)); }
};

// The open ends of t (none for types without one).
std::vector<OpenEnd> open_ends(const Template& t);

// t with its open end `key` moved to local height `level`: beyond the old end the shaft
// goes on as an elliptic cylinder of the end's section, before it the shaft is shortened
// and everything else is unchanged. kInvalidArgument when t has no such end or the
// result does not validate (a cut through the condyles or the plateau: the message says
// which).
Result<Template> with_open_end(const Template& t, const std::string& key, double level);

}  // namespace voxmesh::templates
