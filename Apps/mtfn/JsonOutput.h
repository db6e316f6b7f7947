#pragma once
// Matrices as nested JSON arrays (rows), for what mtfn prints on stdout.
#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace mtfn::cli {

template <class M>
nlohmann::json toJsonMatrix(const M& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

} // namespace mtfn::cli
