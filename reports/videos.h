// The runs of the report's Videos section (`qwr report --videos`): per env, the median seed of
// each label. Only the choice is made here; the application plays the runs' checkpoints
// (reports/ links no environment and no renderer) and hands the clips back in
// ReportData::videos, which the section shows (reports/videos_section.cc).
#ifndef QWR_REPORTS_VIDEOS_H_
#define QWR_REPORTS_VIDEOS_H_

#include <vector>

#include "reports/builder.h"
#include "reports/report_data.h"

namespace qwr::reports {

// For each env (in the report's order) and each label on it (configurations split as the
// report splits them; the random and behaviour labels of `options` left out: they have no
// trained policy), the median seed by final score: the done runs whose evaluation at their
// budget is a finite number, ordered by that score, ties by seed, then by run id; of n runs
// the one at 0-based position (n - 1) / 2 (the median for odd n, the lower of the two middle
// runs for even n). Each clip has env, label, run_id, seed, score and runs set.
std::vector<VideoClip> PickVideoRuns(const ReportData& data, const ReportOptions& options);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_VIDEOS_H_
