#pragma once
// The batch report as one self-contained HTML page: a thumbnail per rigged file,
// status, warnings and key numbers; failures first; columns sortable; no network.
#include "autorig/tools/batch.h"
#include <string>
#include <vector>

namespace autorig {

struct BatchReportHtmlOptions {
    int thumbnail_size = 160; ///< pixels per side of each thumbnail (front view)
    int threads = 0;          ///< thumbnails are rendered in parallel; the page does not depend on it
};

/// The page. For every result with status Ok or Skipped whose output loads with
/// load_rigged_gltf, a front-view preview is rendered; a file that cannot be loaded or
/// drawn gets a "no preview" cell instead (the page is still written).
/// thumbnails_dir empty: thumbnails are inlined as data: URIs (one file to hand around).
/// thumbnails_dir set: PNGs are written there (created if needed) as thumb_NNNN.png and
/// the page refers to them as "<last component of thumbnails_dir>/thumb_NNNN.png", i.e.
/// the folder must sit beside the page. Rows are ordered Failed, Cancelled, Skipped, Ok,
/// then by input path; clicking a header sorts by that column, and a URL fragment
/// `#sort=COLUMN` (or `#sort=-COLUMN` for descending) sorts on load.
/// Throws OutputError when a thumbnail file cannot be written.
std::string batch_report_html(const std::vector<BatchResult>& results, double wall_seconds,
                              const std::string& thumbnails_dir = "", const BatchReportHtmlOptions& options = {});

} // namespace autorig
