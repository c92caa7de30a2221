gwrl_library(gwrl_nn gwrl_util Eigen3::Eigen OpenMP::OpenMP_CXX)
