# A C++ project outside the agonist build: it finds the installed agonist package and builds two
# rungs of the ladder against it, 02_fic_axis on agonist::core (the header-only core, Eigen) and
# 04_nullspace_projection on agonist::model (the model layer, Pinocchio).
#
#   cmake --install <agonist build tree> --component cpp --prefix <prefix>   (or a plain install)
#   cmake -S examples/consumer -B <build> -DCMAKE_PREFIX_PATH="<prefix>;<Eigen and Pinocchio>"
#   cmake --build <build> && <build>/02_fic_axis && <build>/04_nullspace_projection
#
# For the pip wheels of Eigen and Pinocchio, `python -m cmeel cmake` prints their prefix.
cmake_minimum_required(VERSION 3.18)
project(agonist_consumer LANGUAGES CXX)

find_package(agonist 0.1 REQUIRED COMPONENTS core model)
message(STATUS "agonist ${agonist_VERSION} from ${agonist_DIR}")

set(ladder "${CMAKE_CURRENT_SOURCE_DIR}/..")
add_executable(02_fic_axis "${ladder}/02_fic_axis.cpp")
target_link_libraries(02_fic_axis PRIVATE agonist::core)

add_executable(04_nullspace_projection "${ladder}/04_nullspace_projection.cpp")
target_link_libraries(04_nullspace_projection PRIVATE agonist::model)
# The installed package carries the bundled MJCF models.
target_compile_definitions(04_nullspace_projection PRIVATE AGONIST_MODELS_DIR="${agonist_MODELS_DIR}")
