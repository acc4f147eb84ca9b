voxmesh_module(image
  SOURCES src/geometry.cpp src/label_image.cpp src/label_ops.cpp src/scalar_image.cpp
  PUBLIC_DEPS voxmesh::core Eigen3::Eigen)
