// Every report page in a real browser (issue 19). The commands of the demo
// and small cases of the others write their reports; `qcd report` writes the
// index over them. Headless Chromium (installed by scripts/setup: the test
// never skips) loads each page inside a checking page that reads, from the
// page as the browser laid it out: every <img> loaded (complete, with a
// width), every figure captioned, the verdict in the first paragraph, the
// page height. Each SVG is read for labelled axes: a rotated y label with a
// word and an x label with its unit in parentheses. Screenshots stay in the
// build tree (test_scratch/browser/*.png) for a person to look at.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/closed_loop_plots.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

namespace fs = std::filesystem;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

const std::string kSource = QCD_SOURCE_DIR;
/// The tallest page allowed (CSS px at 1280 px wide): the reproduction's 42
/// figures in a grid of three fit in about 12 000; one long column of them
/// was 33 000.
constexpr int kMaxPageHeight = 40000;
/// The smallest figure text allowed, in CSS px as the page draws it (issue 35).
constexpr double kMinFontPx = 11.0;
double g_min_font_px = 1e9;  ///< the smallest measured, printed at the end

/// Issue 35: each paving projection's holding share, Σ weight·share / Σ
/// weight over the cells its <metadata id="qcd-paving"> lists (the numbers
/// the colours are drawn from), is the holding volume of certificate.json —
/// `volume` for the selected forms, `volume_by_form` for one form.
void check_paving_shares(const fs::path& folder, int* checked) {
  const nlohmann::json cert = nlohmann::json::parse(slurp((folder / "certificate.json").string()));
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    const std::string name = e.path().filename().string();
    if (!name.starts_with("paving_") || e.path().extension() != ".svg") continue;
    SCOPED_TRACE(e.path().string());
    const std::string svg = slurp(e.path().string());
    // Found by hand, not std::regex: its recursion overflows the stack on
    // the thousands of rows a fine paving's metadata holds.
    const std::size_t at = svg.find("<metadata id=\"qcd-paving\"");
    ASSERT_NE(at, std::string::npos) << "no qcd-paving metadata";
    const std::size_t open_end = svg.find('>', at), close = svg.find("</metadata>", at);
    ASSERT_TRUE(open_end != std::string::npos && close != std::string::npos && close > open_end);
    const std::string tag = svg.substr(at, open_end - at);
    const auto attribute = [&](const std::string& key) {
      const std::size_t k = tag.find(key + "=\"");
      if (k == std::string::npos) return std::string();
      const std::size_t from = k + key.size() + 2;
      return tag.substr(from, tag.find('"', from) - from);
    };
    const std::string form = attribute("data-form"), stated = attribute("data-holding-share");
    ASSERT_FALSE(stated.empty());
    double weight = 0.0, holding = 0.0;
    std::istringstream rows(svg.substr(open_end + 1, close - open_end - 1));
    for (double x0, x1, y0, y1, w, share; rows >> x0 >> x1 >> y0 >> y1 >> w >> share;) {
      EXPECT_GE(share, 0.0);
      EXPECT_LE(share, 1.0);
      weight += w;
      holding += w * share;
    }
    ASSERT_GT(weight, 0.0);
    const double drawn = holding / weight;
    const double volume = form == "selected" ? cert["volume"]["holds"].get<double>()
                                             : cert["volume_by_form"][form]["holds"].get<double>();
    EXPECT_NEAR(drawn, volume, 0.01 * std::max(volume, 1e-3)) << form << " form: the picture holds on " << drawn;
    EXPECT_NEAR(std::stod(stated), drawn, 1e-6);
    std::printf("%s: drawn holding share %.6f, certificate.json %.6f\n", e.path().filename().c_str(), drawn, volume);
    ++*checked;
  }
}

std::string browser() {
  for (const char* b : {"chromium", "chromium-browser", "google-chrome"})
    if (std::system((std::string("command -v ") + b + " >/dev/null 2>&1").c_str()) == 0) return b;
  return "";
}

std::string shell_output(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  return out;
}

/// What the checking page reads off `page` (a report's index.html), laid out
/// at 1280 px in headless Chromium.
nlohmann::json check_in_browser(const std::string& chromium, const fs::path& page) {
  const fs::path checker = page.parent_path() / "__browser_check.html";
  std::ofstream(checker) << R"html(<!doctype html><html><body><pre id="out">not loaded</pre>
<iframe id="f" src=")html" << page.filename().string() << R"html(" style="width:1280px;height:900px"></iframe>
<script>
const f = document.getElementById('f');
f.onload = function () {
  const d = f.contentDocument, o = document.getElementById('out');
  if (!d) { o.textContent = 'no access to the page'; return; }
  const imgs = Array.from(d.images);
  const broken = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'));
  const figs = Array.from(d.querySelectorAll('figure'));
  const uncaptioned = figs.filter(x => { const c = x.querySelector('figcaption'); return !c || !c.textContent.trim(); })
                          .map(x => { const i = x.querySelector('img'); return i ? i.getAttribute('src') : '?'; });
  const p = d.querySelector('p');
  const links = Array.from(d.querySelectorAll('a')).map(a => a.getAttribute('href'));
  const unfolded = Array.from(d.querySelectorAll('table'))
                       .filter(t => t.tBodies.length && t.tBodies[0].rows.length > 20 && !t.closest('details')).length;
  // Each SVG figure's text as the page draws it: the SVG placed at its
  // <img>'s laid-out width, every <text>'s computed font size times the
  // SVG's scale on the screen, in CSS px.
  const fonts = {};
  for (const i of imgs) {
    const src = i.getAttribute('src');
    if (!src.endsWith('.svg') || !(i.complete && i.naturalWidth > 0)) continue;
    const x = new XMLHttpRequest();
    try { x.open('GET', i.src, false); x.send(); } catch (e) { fonts[src] = {error: String(e)}; continue; }
    const svg = new DOMParser().parseFromString(x.responseText, 'image/svg+xml').documentElement;
    const host = d.createElement('div');
    host.style.cssText = 'position:absolute;left:0;top:0;width:' + i.getBoundingClientRect().width + 'px';
    const placed = d.importNode(svg, true);
    placed.style.width = '100%';
    placed.style.height = 'auto';
    host.appendChild(placed);
    d.body.appendChild(host);
    const scale = placed.getScreenCTM() ? placed.getScreenCTM().a : 0;
    let min = 1e9, count = 0;
    for (const t of placed.querySelectorAll('text')) {
      if (!t.textContent.trim()) continue;
      min = Math.min(min, parseFloat(d.defaultView.getComputedStyle(t).fontSize) * scale);
      ++count;
    }
    fonts[src] = {min_px: count ? min : null, texts: count, img_width: i.getBoundingClientRect().width};
    host.remove();
  }
  // File names the page's text names (not after a '/': a path outside the folder).
  const named = Array.from(new Set((d.body.innerText.match(/(?:^|[\s(,;:'"`])[A-Za-z0-9_.-]+\.(?:json|yaml|csv|svg|md|html)\b/g) || [])
                                      .map(m => m.replace(/^[\s(,;:'"`]/, ''))));
  o.textContent = JSON.stringify({images: imgs.map(i => i.getAttribute('src')), broken: broken, figures: figs.length,
                                  uncaptioned: uncaptioned, first: p ? p.textContent.slice(0, 300) : '',
                                  height: d.documentElement.scrollHeight, links: links, unfolded: unfolded,
                                  fonts: fonts, named: named});
};
</script></body></html>
)html";
  const std::string dom =
      shell_output(chromium + " --headless --disable-gpu --no-sandbox --allow-file-access-from-files "
                              "--virtual-time-budget=20000 --dump-dom 'file://" +
                   fs::absolute(checker).string() + "' 2>/dev/null");
  fs::remove(checker);
  std::smatch m;
  if (!std::regex_search(dom, m, std::regex(R"re(<pre id="out">([\s\S]*?)</pre>)re"))) return {{"error", "no result in the dumped DOM: " + dom.substr(0, 300)}};
  std::string text = m[1].str();
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}})
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  try {
    return nlohmann::json::parse(text);
  } catch (const std::exception&) {
    return {{"error", "the checking page says: " + text}};
  }
}

/// Labelled axes of a gnuplot SVG: a rotated text with a word (the y
/// label) and a text with a unit in parentheses, "t (s)" (the x label).
void expect_labelled_axes(const fs::path& svg) {
  const std::string s = slurp(svg.string());
  if (svg.filename().string().find("path3d") != std::string::npos) {  // splot: x, y, z labels, none rotated
    const std::regex label(R"re(<text>(?:<tspan[^>]*>)?[^<]*[A-Za-z][^<]*\([^<)]+\)[^<]*<)re");
    EXPECT_GE(std::distance(std::sregex_iterator(s.begin(), s.end(), label), std::sregex_iterator()), 3) << svg
        << ": a 3-D path needs its x, y and z labels with units";
    return;
  }
  // gnuplot writes labels `noenhanced` as <text>…</text>, tick marks in a <tspan>.
  const std::regex rotated(R"re(rotate\(270\)[^>]*>\s*<text>(?:<tspan[^>]*>)?[^<]*[A-Za-z][^<]*<)re");
  EXPECT_TRUE(std::regex_search(s, rotated)) << svg << ": no y-axis label";
  const std::regex unit(R"re(<text>(?:<tspan[^>]*>)?[^<]*[A-Za-z][^<]*\([^<)]+\)[^<]*<)re");
  EXPECT_TRUE(std::regex_search(s, unit)) << svg << ": no axis label with a unit in parentheses";
}

void check_page(const std::string& chromium, const fs::path& page, const std::string& verdict_word,
                const fs::path& shots) {
  SCOPED_TRACE(page.string());
  ASSERT_TRUE(fs::exists(page));
  const nlohmann::json j = check_in_browser(chromium, page);
  ASSERT_FALSE(j.contains("error")) << j["error"];
  EXPECT_TRUE(j["broken"].empty()) << "broken images: " << j["broken"].dump();
  EXPECT_TRUE(j["uncaptioned"].empty()) << "figures without a caption: " << j["uncaptioned"].dump();
  EXPECT_EQ(j["figures"].get<std::size_t>(), j["images"].size());  // every image is a captioned figure
  const std::string first = j["first"];
  EXPECT_NE(first.find(verdict_word), std::string::npos) << "first paragraph: " << first;
  EXPECT_GT(j["height"].get<int>(), 100);
  EXPECT_LE(j["height"].get<int>(), kMaxPageHeight);
  // Every link resolves (the nav's index, the spec, the index's reports), and
  // a report links the index and docs/SPEC.md.
  bool to_index = false, to_spec = false;
  for (const auto& href : j["links"]) {
    const std::string h = href.get<std::string>();
    if (h.rfind("http", 0) == 0) continue;
    EXPECT_TRUE(fs::exists(page.parent_path() / h.substr(0, h.find('#')))) << "dead link " << h;
    to_index = to_index || h == "../index.html";
    to_spec = to_spec || h.ends_with("docs/SPEC.md");
  }
  if (!verdict_word.empty()) {
    EXPECT_TRUE(to_index) << "no link to the index of all reports";
    EXPECT_TRUE(to_spec) << "no link to docs/SPEC.md";
  }
  EXPECT_EQ(j["unfolded"].get<int>(), 0) << "tables of more than 20 rows outside a <details>";
  // Figure text readable at the page's width (issue 35): every SVG's
  // smallest text, measured as laid out, at least 11 CSS px.
  for (const auto& [src, f] : j["fonts"].items()) {
    ASSERT_FALSE(f.contains("error")) << src << ": " << f["error"];
    if (f["min_px"].is_null()) continue;
    EXPECT_GE(f["min_px"].get<double>(), kMinFontPx) << src << " drawn " << f["img_width"] << " px wide";
    g_min_font_px = std::min(g_min_font_px, f["min_px"].get<double>());
  }
  EXPECT_EQ(j["fonts"].size(), std::size_t(std::count_if(j["images"].begin(), j["images"].end(), [](const auto& i) {
              return i.template get<std::string>().ends_with(".svg");
            })))
      << "an SVG figure not measured";
  // Every file the page names is in its folder (issue 35: a design not
  // achieved listed certificate.json and falsification.json).
  for (const auto& n : j["named"]) {
    const std::string name = n.get<std::string>();
    EXPECT_TRUE(fs::exists(page.parent_path() / name)) << "the page names " << name << ", which is not in its folder";
  }
  for (const auto& src : j["images"]) {
    const fs::path file = page.parent_path() / src.get<std::string>();
    if (file.extension() == ".svg" && fs::exists(file)) expect_labelled_axes(file);
  }
  const std::string name = page.parent_path().filename().string() + ".png";
  std::system((chromium + " --headless --disable-gpu --no-sandbox --hide-scrollbars --window-size=1280,2400 "
                          "--screenshot='" + (shots / name).string() + "' 'file://" + fs::absolute(page).string() +
               "' >/dev/null 2>&1").c_str());
  EXPECT_TRUE(fs::exists(shots / name) && fs::file_size(shots / name) > 10000) << shots / name;
}

TEST(Browser, EveryReportPageLoadsWithCaptionsLabelledAxesAndItsVerdictFirst) {
  const std::string chromium = browser();
  ASSERT_FALSE(chromium.empty()) << "no Chromium: scripts/setup installs Debian's chromium (a test dependency)";
  const fs::path dir = fresh_dir("browser");
  const fs::path shots = dir;
  struct Report {
    std::string args, folder, verdict_word;
  };
  std::vector<Report> reports = {
      {"reproduce", "reproduction", "Verdict"},
      {"certify " + kSource + "/cases/certify/paper_mass20.yaml", "certificate", "Verdict"},
      {"design " + kSource + "/tests/loop/cases/design_small.yaml", "design", "Verdict"},
      {"falsify " + kSource + "/tests/verify/cases/falsify_gentle.yaml", "falsification", "Verdict"},
      {"bound " + kSource + "/cases/bound/paper_box.yaml", "bound", "Verdict"},
      {"synthesize " + kSource + "/tests/app/cases/synthesis_small.yaml", "synthesis", "Verdict"},
      {"montecarlo " + kSource + "/tests/app/cases/montecarlo_threshold.yaml --runs 50", "montecarlo", "Verdict"},
      {"identify " + kSource + "/cases/identify/crazyflie_log10_test.yaml --data " + kSource +
           "/data/crazyflie/log10_30_66.csv", "identification", "Verdict"},
  };
  // A design that is not achieved (x beyond the tilt limit, as in
  // test_design_loop) still shows its rounds in figures and lists only the
  // files it wrote (issue 35).
  const std::string beyond_tilt = qcd::testing::edited_copy(
      kSource + "/tests/loop/cases/design_small.yaml",
      {{"disturbances: {s_en: 0.05, A_ae: 0.5}", "disturbances: {s_en: 0.5, A_ae: 0.5}"},
       {"  channels: [phi, theta, psi, z]\n  disturbances", "  channels: [phi, theta, psi, z, x]\n  disturbances"},
       {"u_z: [0.0, 20.0]", "u_z: [9.0, 20.0]"},
       {"certify:\n  channels: [phi, theta, psi, z]", "certify:\n  channels: [phi, theta, psi, z, x]"}},
      (dir / "design_beyond_tilt.yaml").string());
  reports.push_back({"design " + beyond_tilt, "design_not_achieved", "Verdict"});
  std::string folders;
  for (const Report& r : reports) {
    const fs::path out = dir / r.folder;
    const auto run = run_qcd(r.args + " --out " + out.string());
    ASSERT_EQ(run.status, 0) << r.args << "\n" << run.output;
    folders += ' ';  // appends, not a chain of operator+ (GCC 12's -Wrestrict false positive)
    folders += out.string();
  }
  const auto index = run_qcd("report --out " + dir.string() + folders);
  ASSERT_EQ(index.status, 0) << index.output;
  for (const Report& r : reports) check_page(chromium, dir / r.folder / "index.html", r.verdict_word, shots);
  check_page(chromium, dir / "index.html", "", shots);
  std::printf("smallest figure text on the pages: %.2f px\n", g_min_font_px);
  int pavings = 0;
  check_paving_shares(dir / "certificate", &pavings);
  EXPECT_GT(pavings, 0) << "no paving projection drawn";
  if (fs::exists(dir / "design" / "certificate.json")) check_paving_shares(dir / "design", &pavings);
  {
    const std::string page = slurp((dir / "design_not_achieved" / "index.html").string());
    EXPECT_NE(page.find("Verdict: not achieved"), std::string::npos);
    EXPECT_NE(page.find("figures/rounds_dplus.svg"), std::string::npos) << "a design not achieved shows its rounds";
    EXPECT_TRUE(fs::exists(dir / "design_not_achieved" / "figures" / "rounds_dplus.svg"));
  }
  // The index names each report's command and case (issue 35).
  const std::string top = slurp((dir / "index.html").string());
  for (const Report& r : reports) {
    const std::string command = "qcd " + r.args.substr(0, r.args.find(' '));
    EXPECT_NE(top.find("<code>" + command + "</code>"), std::string::npos) << command;
    const auto space = r.args.find(' ');
    if (space != std::string::npos) {
      const std::string case_name = fs::path(r.args.substr(space + 1, r.args.find(' ', space + 1) - space - 1)).stem().string();
      EXPECT_NE(top.find(", case " + case_name + "<"), std::string::npos) << "the index does not name the case " << case_name;
    }
  }
}

}  // namespace

namespace {

/// The largest number among an SVG's tick labels (gnuplot writes them as <tspan>s).
double largest_tick(const std::string& svg) {
  double top = -1e300;
  const std::regex tick(R"re(<tspan[^>]*>\s*(-?[0-9.]+)\s*</tspan>)re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), tick); it != std::sregex_iterator(); ++it)
    top = std::max(top, std::stod((*it)[1].str()));
  return top;
}

TEST(Reports, TheReferenceLineIsTheTrajectorysOverTheWholeHorizon) {
  // Issue 35: the reproduction's z reference stopped at 6 s where the first
  // run diverged. Two runs that end at 0.4 s (diverged) and 1 s, the
  // trajectory's reference over 3 s: the z figure's time axis reaches 3 s
  // (the reference), the φ figure's (no reference line) only the runs' 1 s.
  std::vector<qcd::reports::RunSignals> runs(2);
  for (int r = 0; r < 2; ++r) {
    runs[std::size_t(r)].label = r == 0 ? "diverged" : "flown";
    for (int k = 0; k <= (r == 0 ? 40 : 100); ++k) {
      runs[std::size_t(r)].t.push_back(0.01 * k);
      for (int c = 0; c < 6; ++c) {
        runs[std::size_t(r)].output[std::size_t(c)].push_back(0.3 * 0.01 * k);
        runs[std::size_t(r)].reference[std::size_t(c)].push_back(0.3);
      }
    }
  }
  const qcd::reports::RunSignals reference =
      qcd::reports::sampled_reference(3.0, 301, [](double t) { return std::array<double, 3>{0.1 * t, 0.0, 0.0}; });
  ASSERT_EQ(reference.t.size(), 301u);
  EXPECT_DOUBLE_EQ(reference.t.back(), 3.0);
  EXPECT_DOUBLE_EQ(reference.reference[3].back(), 0.3);  // z = 0.1 t at 3 s
  const fs::path dir = fresh_dir("reports_reference");
  std::vector<std::string> notes;
  const auto files = qcd::reports::plot_comparison(runs, dir.string(), "cmp", "test", &notes, &reference);
  ASSERT_FALSE(files.empty()) << (notes.empty() ? "" : notes.front());
  EXPECT_GE(largest_tick(slurp((dir / "cmp_z.svg").string())), 3.0);
  EXPECT_LT(largest_tick(slurp((dir / "cmp_phi.svg").string())), 1.5);
}

}  // namespace
