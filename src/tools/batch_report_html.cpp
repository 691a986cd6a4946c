// The batch report page: one HTML file, inline CSS and JS, thumbnails as data: URIs
// (or PNG files beside it), so it opens offline in any browser.
#include "autorig/tools/batch_report_html.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/core/parallel.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/preview.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <sstream>

namespace fs = std::filesystem;

namespace autorig {

namespace {

std::string html_escape(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (char c : s) {
        switch (c) {
        case '&':
            out += "&amp;";
            break;
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '"':
            out += "&quot;";
            break;
        case '\'':
            out += "&#39;";
            break;
        default:
            out += c;
        }
    }
    return out;
}

std::string base64(const std::string& in) {
    static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        const unsigned v = unsigned(static_cast<unsigned char>(in[i])) << 16 |
                           unsigned(static_cast<unsigned char>(in[i + 1])) << 8 | static_cast<unsigned char>(in[i + 2]);
        out += tbl[v >> 18 & 63];
        out += tbl[v >> 12 & 63];
        out += tbl[v >> 6 & 63];
        out += tbl[v & 63];
    }
    if (i < in.size()) {
        unsigned v = unsigned(static_cast<unsigned char>(in[i])) << 16;
        if (i + 1 < in.size()) v |= unsigned(static_cast<unsigned char>(in[i + 1])) << 8;
        out += tbl[v >> 18 & 63];
        out += tbl[v >> 12 & 63];
        out += i + 1 < in.size() ? tbl[v >> 6 & 63] : '=';
        out += '=';
    }
    return out;
}

// Failures first, then the rigs flagged for review, so the page opens on what needs a person.
int status_rank(const BatchResult& r) {
    switch (r.status) {
    case BatchStatus::Failed:
        return 0;
    case BatchStatus::Cancelled:
        return 2;
    case BatchStatus::Skipped:
        return 3;
    case BatchStatus::Ok:
        return needs_review(r) ? 1 : 4;
    }
    return 5;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

struct Thumb {
    std::string png; // encoded bytes, empty when there is none
    std::string why; // reason for no thumbnail
};

const char* kStyle = R"(body{font:14px/1.4 system-ui,sans-serif;margin:16px;background:#f6f6f8;color:#222}
h1{font-size:20px;margin:0 0 4px}.summary{margin:0 0 12px;color:#444}
table{border-collapse:collapse;background:#fff;width:100%}
th,td{border:1px solid #ddd;padding:4px 8px;vertical-align:top;text-align:left}
th{background:#eceef2;cursor:pointer;user-select:none;white-space:nowrap}
th[aria-sort=ascending]::after{content:" \25B2"}th[aria-sort=descending]::after{content:" \25BC"}
td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.failed td.status,tr.cancelled td.status{color:#b00020;font-weight:600}
tr.skipped td.status{color:#666}tr.ok td.status{color:#106b21;font-weight:600}
tr.review td.status{color:#a05a00;font-weight:600}
img.thumb{display:block;background:#262830}.nothumb{color:#888;font-size:12px}
ul{margin:0;padding-left:16px}.err{color:#b00020}.path{word-break:break-all})";

// Sorting: each cell carries data-v (and data-num for numbers); ties keep the
// original (failures-first) order. #sort=KEY or #sort=-KEY sorts on load.
const char* kScript = R"(
(function(){
var table=document.getElementById('files');
var body=table.tBodies[0];
var heads=table.tHead.rows[0].cells;
var current=-1,desc=false;
function key(row,c){var td=row.cells[c];var v=td.getAttribute('data-v');
  return td.hasAttribute('data-num')?parseFloat(v):v;}
function sortBy(c,d){
  var rows=Array.prototype.slice.call(body.rows);
  rows.sort(function(a,b){var x=key(a,c),y=key(b,c);var r=x<y?-1:(x>y?1:0);if(d)r=-r;
    return r!==0?r:(parseInt(a.getAttribute('data-i'),10)-parseInt(b.getAttribute('data-i'),10));});
  for(var i=0;i<rows.length;i++)body.appendChild(rows[i]);
  for(var h=0;h<heads.length;h++)heads[h].removeAttribute('aria-sort');
  heads[c].setAttribute('aria-sort',d?'descending':'ascending');
  current=c;desc=d;
}
for(var h=0;h<heads.length;h++){(function(c){if(!heads[c].hasAttribute('data-key'))return;
  heads[c].addEventListener('click',function(){sortBy(c,current===c?!desc:false);});})(h);}
var m=/sort=(-?)([a-z_]+)/.exec(window.location.hash||'');
if(m){for(var k=0;k<heads.length;k++)if(heads[k].getAttribute('data-key')===m[2])sortBy(k,m[1]==='-');}
window.addEventListener('load',function(){var n=0,im=document.querySelectorAll('img.thumb');
  for(var i=0;i<im.length;i++)if(im[i].complete&&im[i].naturalWidth>0)n++;
  document.body.setAttribute('data-thumbs-loaded',String(n));});
document.body.setAttribute('data-ready','1');
})();
)";

} // namespace

std::string batch_report_html(const std::vector<BatchResult>& results, double wall_seconds,
                              const std::string& thumbnails_dir, const BatchReportHtmlOptions& options) {
    // Thumbnails first (the slow part), one slot per result.
    std::vector<Thumb> thumbs(results.size());
    parallel_for(results.size(), options.threads, [&](std::size_t i) {
        const BatchResult& r = results[i];
        if ((r.status != BatchStatus::Ok && r.status != BatchStatus::Skipped) || r.item.output.empty()) return;
        try {
            const Rig rig = load_rigged_gltf(r.item.output);
            PreviewOptions po;
            po.size = options.thumbnail_size;
            po.threads = 1;
            thumbs[i].png = encode_png(render_preview(rig, po));
        } catch (const std::exception& e) {
            thumbs[i].why = e.what();
        }
    });

    std::string href_dir;
    if (!thumbnails_dir.empty()) {
        std::error_code ec;
        fs::create_directories(thumbnails_dir, ec);
        if (ec) throw OutputError(thumbnails_dir + ": cannot create the thumbnail folder: " + ec.message());
        href_dir = fs::path(thumbnails_dir).lexically_normal().filename().string();
        if (href_dir.empty()) href_dir = fs::path(thumbnails_dir).lexically_normal().parent_path().filename().string();
    }

    std::vector<std::size_t> order(results.size());
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const int ra = status_rank(results[a]), rb = status_rank(results[b]);
        if (ra != rb) return ra < rb;
        return results[a].item.input < results[b].item.input;
    });

    std::size_t n_ok = 0, n_failed = 0, n_skipped = 0, n_cancelled = 0, n_warn = 0, n_review = 0;
    for (const BatchResult& r : results) {
        n_review += needs_review(r);
        n_ok += r.status == BatchStatus::Ok;
        n_failed += r.status == BatchStatus::Failed;
        n_skipped += r.status == BatchStatus::Skipped;
        n_cancelled += r.status == BatchStatus::Cancelled;
        n_warn += !r.stats.warnings.empty();
    }

    std::ostringstream o;
    o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      << "<link rel=\"icon\" href=\"data:,\">\n"
      << "<title>autorig batch report</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n"
      << "<h1>autorig batch report</h1>\n<p class=\"summary\" id=\"summary\">" << results.size() << " file(s): " << n_ok
      << " ok, " << n_review << " to review, " << n_failed << " failed, " << n_skipped << " skipped, " << n_cancelled
      << " cancelled; " << n_warn << " with warnings; " << html_escape(fmt("%.1f", wall_seconds))
      << " s wall time (autorig " << AUTORIG_VERSION << ")</p>\n";
    o << "<table id=\"files\">\n<thead><tr><th>preview</th><th data-key=\"file\">file</th>"
      << "<th data-key=\"status\">status</th><th data-key=\"review\">review</th>"
      << "<th data-key=\"warnings\">warnings / error</th>"
      << "<th data-key=\"vertices\">vertices</th><th data-key=\"triangles\">triangles</th>"
      << "<th data-key=\"joints\">joints</th><th data-key=\"seconds\">seconds</th></tr></thead>\n<tbody>\n";

    std::size_t row = 0;
    for (const std::size_t i : order) {
        const BatchResult& r = results[i];
        const Thumb& t = thumbs[i];
        const bool has_stats = r.status == BatchStatus::Ok;
        const bool flagged = needs_review(r);
        const std::string status = r.status == BatchStatus::Ok && flagged ? "review" : to_string(r.status);
        o << "<tr class=\"" << html_escape(status) << "\" data-i=\"" << row++ << "\">";
        // preview
        o << "<td class=\"preview\">";
        if (!t.png.empty()) {
            std::string src;
            if (thumbnails_dir.empty()) {
                src = "data:image/png;base64," + base64(t.png);
            } else {
                char name[32];
                std::snprintf(name, sizeof name, "thumb_%04zu.png", i);
                write_file_atomically((fs::path(thumbnails_dir) / name).string(), t.png);
                src = href_dir + "/" + name;
            }
            o << "<img class=\"thumb\" width=\"" << options.thumbnail_size << "\" height=\"" << options.thumbnail_size
              << "\" alt=\"" << html_escape(fs::path(r.item.input).filename().string()) << "\" src=\""
              << html_escape(src) << "\">";
        } else if (r.status == BatchStatus::Ok || r.status == BatchStatus::Skipped) {
            o << "<span class=\"nothumb\">" << html_escape(t.why.empty() ? "no preview" : "no preview: " + t.why)
              << "</span>";
        } else {
            o << "<span class=\"nothumb\">&ndash;</span>";
        }
        o << "</td>";
        // file
        o << "<td class=\"path\" data-v=\"" << html_escape(r.item.input) << "\">" << html_escape(r.item.input);
        if (!r.item.output.empty() && (r.status == BatchStatus::Ok || r.status == BatchStatus::Skipped || flagged))
            o << "<br><small>&rarr; " << html_escape(r.item.output) << "</small>";
        o << "</td>";
        // status: numeric key so failures sort first
        o << "<td class=\"status\" data-num data-v=\"" << status_rank(r) << "\">" << html_escape(status);
        if (r.status == BatchStatus::Failed) o << " (exit " << r.exit_code << ")";
        o << "</td>";
        // review: the score sorts (lowest first: the likeliest wrong rigs), the reasons say why
        if (r.stats.joints == 0) {
            o << "<td class=\"num\" data-num data-v=\"2\">&ndash;</td>";
        } else {
            o << "<td data-num data-v=\"" << fmt("%.6f", r.stats.review.score) << "\">"
              << (flagged ? "<strong>needed</strong> " : "") << fmt("%.2f", r.stats.review.score);
            if (!r.stats.review.reasons.empty()) {
                o << "<ul>";
                for (const ReviewReason& k : r.stats.review.reasons) o << "<li>" << html_escape(k.message) << "</li>";
                o << "</ul>";
            }
            o << "</td>";
        }
        // warnings / error
        o << "<td data-num data-v=\"" << (r.status == BatchStatus::Failed ? 1000000 : 0) + r.stats.warnings.size()
          << "\">";
        if (!r.error.empty()) o << "<div class=\"err\">" << html_escape(r.error) << "</div>";
        if (!r.stats.warnings.empty()) {
            o << "<ul>";
            for (const std::string& w : r.stats.warnings) o << "<li>" << html_escape(w) << "</li>";
            o << "</ul>";
        }
        o << "</td>";
        auto num = [&](std::size_t v) {
            if (has_stats)
                o << "<td class=\"num\" data-num data-v=\"" << v << "\">" << v << "</td>";
            else
                o << "<td class=\"num\" data-num data-v=\"-1\">&ndash;</td>";
        };
        num(r.stats.vertices);
        num(r.stats.triangles);
        num(r.stats.joints);
        o << "<td class=\"num\" data-num data-v=\"" << fmt("%.6f", r.seconds) << "\">" << fmt("%.2f", r.seconds)
          << "</td>";
        o << "</tr>\n";
    }
    o << "</tbody>\n</table>\n<script>" << kScript << "</script>\n</body>\n</html>\n";
    return o.str();
}

} // namespace autorig
