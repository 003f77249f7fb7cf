// The clips of `qwr report --videos`: the runs reports/videos.h picks (the median seed of each
// label on each env), restored from their checkpoints (harness/restore.h, as `qwr video` does)
// and played (app/video_clip.h); a run that cannot be shown gets the reason instead.
#ifndef QWR_APP_REPORT_VIDEOS_H_
#define QWR_APP_REPORT_VIDEOS_H_

#include <cstdint>
#include <string>

#include "db/store.h"
#include "reports/builder.h"
#include "reports/report_data.h"

namespace qwr::app {

struct ReportVideoOptions {
  // a folder holding the runs' checkpoints as RUN_ID.ckpt (e.g. a campaign's
  // table1.sqlite.checkpoints/), read instead of the paths the runs record (empty: those)
  std::string checkpoints;
  int64_t max_steps = 300;  // env steps of evaluation episode 0 each clip shows at most
};

// The Videos section of the report of `data` (read from `store`). Never throws for a run it
// cannot show: the clip says why (no checkpoint recorded, none at the path, an unreadable
// checkpoint, an env without a renderer, no OSMesa).
reports::VideoSection ReportVideos(db::Store& store, const reports::ReportData& data,
                                   const reports::ReportOptions& options,
                                   const ReportVideoOptions& video);

}  // namespace qwr::app

#endif  // QWR_APP_REPORT_VIDEOS_H_
