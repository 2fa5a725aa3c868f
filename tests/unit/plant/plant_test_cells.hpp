#pragma once
// The reference cells for the plant tests and benchmark: deploy/cells/<name>.textproto through the
// cell loader (cdpr::test::cell).

#include <string>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::plant_test {

// The cell `name` ("romp" or "rowc"), loaded once and cached.
inline const CellModel& plant_cell(const std::string& name) { return cdpr::test::cell(name); }

}  // namespace cdpr::plant_test
