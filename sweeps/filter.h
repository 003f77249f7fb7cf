// Cell filters of `qwr sweep --only key=v1,v2`: run, list or submit one tier or one env of a
// sweep without editing its file. Filters on different keys must all hold; the values of one
// filter are alternatives.
#ifndef QWR_SWEEPS_FILTER_H_
#define QWR_SWEEPS_FILTER_H_

#include <string>
#include <string_view>
#include <vector>

#include "sweeps/plan.h"

namespace qwr::sweeps {

struct CellFilter {
  std::string key;  // label, algo, preset, env or seed
  std::vector<std::string> values;
};

// "key=v1,v2" → a filter; UsageError naming the valid keys or the empty value.
CellFilter ParseCellFilter(std::string_view text);

// The cells every filter accepts, in plan order with their plan indices. A label filter matches
// the cell's label or its entry label (the label before the grid values: "QWR-LSE" matches
// "QWR-LSE temperature=0.5"). UsageError if a value matches no cell of the plan (a typo would
// otherwise select nothing silently), naming the values that exist.
Plan FilterPlan(const Plan& plan, const std::vector<CellFilter>& filters);

// "label in {QWR-LSE, AWR-trax}; env in {Hopper}", for the dry run.
std::string DescribeFilters(const std::vector<CellFilter>& filters);

}  // namespace qwr::sweeps

#endif  // QWR_SWEEPS_FILTER_H_
