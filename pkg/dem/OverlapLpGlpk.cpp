// Reference solver of the block-overlap programme: GLPK's primal simplex on a
// fresh problem per call (see OverlapLp.hpp for the programme).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <glpk.h>

#include "pkg/dem/OverlapLp.hpp"

namespace rockscour::dem {

OverlapLpResult solveOverlapGlpk(PlaneSpan a, PlaneSpan b) {
  validateOverlapPlanes(a, b);
  const int m = a.count + b.count;
  if (m == 0) throw std::invalid_argument("overlap LP: no planes (the programme is unbounded)");

  // GLPK prints through its per-thread environment; msg_lev below covers the
  // simplex itself, glp_term_out everything else (e.g. problem warnings).
  // One solve at a time: the dedicated solver falls back to GLPK from worker
  // threads, and whether GLPK's environment is thread-local depends on how
  // the library was built.
  static std::mutex glpkMutex;
  const std::lock_guard<std::mutex> lock(glpkMutex);
  glp_term_out(GLP_OFF);
  std::unique_ptr<glp_prob, decltype(&glp_delete_prob)> lp(glp_create_prob(), &glp_delete_prob);
  glp_set_obj_dir(lp.get(), GLP_MIN);

  // Columns 1..3: x (free), column 4: s (free, the objective).
  glp_add_cols(lp.get(), 4);
  for (int j = 1; j <= 4; ++j) glp_set_col_bnds(lp.get(), j, GLP_FR, 0.0, 0.0);
  glp_set_obj_coef(lp.get(), 4, 1.0);

  // GLPK's feasibility tolerances are relative to 1 + |bound|: the offsets are
  // divided by their largest magnitude L so that they hold relative to the
  // problem's size, and x, s are scaled back by L at the end.
  double scale = 0;
  for (int i = 0; i < m; ++i) scale = std::max(scale, std::abs(i < a.count ? a.offsets[i] : b.offsets[i - a.count]));
  if (!(scale > 0)) scale = 1;

  // Row i: a_i . x - s <= b_i / L. GLPK's arrays are 1-based (element 0 unused).
  glp_add_rows(lp.get(), m);
  std::vector<int> rowIndex(1 + 4 * m), colIndex(1 + 4 * m);
  std::vector<double> value(1 + 4 * m);
  int k = 1;
  for (int i = 0; i < m; ++i) {
    const bool inA = i < a.count;
    const Eigen::Vector3d& n = inA ? a.normals[i] : b.normals[i - a.count];
    const double offset = inA ? a.offsets[i] : b.offsets[i - a.count];
    glp_set_row_bnds(lp.get(), i + 1, GLP_UP, 0.0, offset / scale);
    for (int j = 0; j < 4; ++j, ++k) {
      rowIndex[k] = i + 1;
      colIndex[k] = j + 1;
      value[k] = j < 3 ? n[j] : -1.0;
    }
  }
  glp_load_matrix(lp.get(), 4 * m, rowIndex.data(), colIndex.data(), value.data());

  glp_smcp parameters;
  glp_init_smcp(&parameters);
  parameters.msg_lev = GLP_MSG_OFF;
  // The defaults (1e-7) leave the reported optimum up to ~1e-7 L off (a basic row
  // slightly violated, a reduced cost slightly negative): too coarse for a reference.
  parameters.tol_bnd = 1e-12;
  parameters.tol_dj = 1e-12;
  // The tight tolerances can stall the simplex on a highly degenerate vertex
  // (the faces of a rock mass meet many at a point, exactly): it then stops at
  // the iteration cap and solves again at GLPK's default tolerances, so that
  // it never hangs (measured: a 189-block rock mass hung in glp_simplex).
  parameters.it_lim = 20 * m + 200;
  int rc = glp_simplex(lp.get(), &parameters);
  if (rc == GLP_EITLIM) {
    glp_init_smcp(&parameters);
    parameters.msg_lev = GLP_MSG_OFF;
    parameters.it_lim = 200 * m + 2000;
    glp_std_basis(lp.get());
    rc = glp_simplex(lp.get(), &parameters);
  }
  const int status = glp_get_status(lp.get());
  if (status == GLP_UNBND)
    throw std::invalid_argument("overlap LP is unbounded: the planes of the two blocks enclose no bounded region");
  if (rc != 0 || status != GLP_OPT)
    throw std::runtime_error("overlap LP: GLPK simplex failed (glp_simplex returned " + std::to_string(rc) +
                             ", status " + std::to_string(status) + ")");

  OverlapLpResult result;
  for (int j = 0; j < 3; ++j) result.point[j] = scale * glp_get_col_prim(lp.get(), j + 1);
  // The clearance at the returned point, so that it is consistent with the
  // point's slacks (column 4 may differ by GLPK's tolerance).
  result.clearance = -std::numeric_limits<double>::infinity();
  for (const PlaneSpan& set : {a, b})
    for (int i = 0; i < set.count; ++i)
      result.clearance = std::max(result.clearance, set.normals[i].dot(result.point) - set.offsets[i]);
  // The optimal vertex: rows non-basic at their upper bound are the active
  // constraints that define it (4 when x and s are all basic, the usual case).
  int active = 0;
  for (int i = 0; i < m && active < 4; ++i)
    if (glp_get_row_stat(lp.get(), i + 1) == GLP_NU) result.basis[active++] = i;
  result.iterations = glp_get_it_cnt(lp.get());
  return result;
}

}  // namespace rockscour::dem
