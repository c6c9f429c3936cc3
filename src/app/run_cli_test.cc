// End-to-end tests of `jointdq run` and `jointdq demo`: the real binary on a small synthetic
// joint video, the report folder, stage reuse, the history, batch manifests and bad input.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "testing/run_command.h"

namespace {

namespace fs = std::filesystem;

using jointdq::testing::CommandResult;

CommandResult Jointdq(const std::string& args) {
  return jointdq::testing::RunCommand(std::string(JOINTDQ_EXE) + " " + args);
}

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

class RunCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointdq_run_cli_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }

  // A video of a synthetic joint with markers (16 frames 960x540 unless asked otherwise);
  // returns the --marker-size arguments for its markers.
  std::string RenderJoint(const std::string& name, const std::string& size =
                                                       "--frames 16 "
                                                       "--width 960 "
                                                       "--height 540") const {
    const CommandResult r = Jointdq("synth --out " + P(name) + " --seed 11 --surface parking " +
                                    size + " --markers --video -q --threads 2");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json scene = ReadJson(dir_ / name / "scene.json");
    std::string sizes;
    for (const auto& m : scene["markers"]) {
      sizes += " --marker-size " + std::to_string(m["id"].get<int>()) + ":" +
               std::to_string(m["size_mm"].get<double>());
    }
    return sizes;
  }

  fs::path dir_;
};

TEST_F(RunCliTest, ReportReuseHistoryAndManifest) {
  const std::string sizes = RenderJoint("joint");
  const std::string video = P("joint/video.mp4");
  const std::string db = P("history.sqlite");
  CommandResult r = Jointdq("run " + video + " --out " + P("report") + sizes +
                            " --joint-id J-1 --site 'Test St' --date 2026-05-01 --db " + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("verdict"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[5/5] report"), std::string::npos) << r.output;
  // The segmentation ran beside the reconstruction and ended before it.
  EXPECT_NE(r.output.find("; segment beside reconstruct for "), std::string::npos) << r.output;
  EXPECT_LT(r.output.find("[2/5] segment "), r.output.find("[3/5] reconstruct ")) << r.output;

  // The report folder.
  for (const char* f :
       {"report.json", "report.html", "mesh.glb", "mesh_damage.ply", "top_view.png",
        "reconstruction/mesh.ply", "colored/0000.png", "masks/0000.png", "probability/0000.png"}) {
    EXPECT_TRUE(fs::exists(dir_ / "report" / f)) << f;
  }
  const nlohmann::json j = ReadJson(dir_ / "report" / "report.json");
  EXPECT_EQ(j["schema"], "jointdq.report");
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["joint"]["id"], "J-1");
  EXPECT_EQ(j["joint"]["date"], "2026-05-01");
  EXPECT_EQ(j["decided_by"], "red");
  EXPECT_EQ(j["scale_source"], "markers");
  EXPECT_EQ(j["threshold"], 230);
  EXPECT_EQ(j["length_mm"], 500.0);
  EXPECT_EQ(j["dmax_mm"], 25.0);
  EXPECT_EQ(j["frames_used"], 16);
  EXPECT_GE(j["frames_registered"].get<int>(), 12);
  EXPECT_GT(j["run_peak_memory_mb"].get<double>(), 10);
  // The keyframes are reconstructed as the video's, matched in their order as `jointdq
  // reconstruct VIDEO` matches them (not all with all, as a folder of 16 photos would be).
  EXPECT_EQ(ReadJson(dir_ / "report" / "reconstruction" / "recon.json")["input"], video);
  const double jdi = j["jdi_percent"].get<double>();
  EXPECT_GE(jdi, 0.0);
  EXPECT_LT(jdi, 100.0);
  EXPECT_EQ(j["acceptable"].get<bool>(), jdi < 3.0);
  EXPECT_DOUBLE_EQ(j["jdi"]["red"]["jdi_percent"].get<double>(), jdi);
  EXPECT_TRUE(j["jdi"]["probability"].is_object());
  EXPECT_EQ(j["sweep"].size(), 21u);
  // Depression growth: on where the groove was found, its area part of the deciding JDI's.
  const nlohmann::json& growth = j["depression_growth"];
  EXPECT_EQ(growth["enabled"].get<bool>(), j["groove_excluded"]["width_mm"].get<double>() > 0);
  EXPECT_GE(growth["area_mm2"].get<double>(), 0.0);
  EXPECT_LE(growth["area_mm2"].get<double>(), j["damage_area_mm2"].get<double>() + 1e-9);
  EXPECT_LE(growth["jdi_percent_without"].get<double>(), jdi + 1e-9);
  for (const auto& s : j["spalls"]) {
    for (const char* k : {"length_mm", "width_mm", "max_depth_mm", "area_mm2", "volume_mm3"}) {
      EXPECT_GE(s[k].get<double>(), 0.0) << k;
    }
    EXPECT_TRUE(s["severity"] == "low" || s["severity"] == "medium" || s["severity"] == "high");
  }
  for (const char* stage : {"frames", "segment", "reconstruct", "quantify", "report", "total"}) {
    EXPECT_TRUE(j["timings_s"].contains(stage)) << stage;
  }
  const nlohmann::json& t = j["timings_s"];
  // The segmentation ran beside the reconstruction: those seconds are counted once.
  const double beside = j["segment_beside_reconstruct_s"].get<double>();
  EXPECT_GT(beside, 0.0);
  EXPECT_LE(beside, t["segment"].get<double>() + 1e-9);
  EXPECT_NEAR(t["total"].get<double>(),
              t["frames"].get<double>() + t["segment"].get<double>() +
                  t["reconstruct"].get<double>() + t["quantify"].get<double>() +
                  t["report"].get<double>() - beside,
              1e-9);
  EXPECT_GE(j["run_wall_s"].get<double>(), t["total"].get<double>() - 1.0);

  // Re-running the same folder reuses the finished stages and records no second inspection.
  r = Jointdq("run " + video + " --out " + P("report") + sizes +
              " --joint-id J-1 --site 'Test St' --date 2026-05-01 --db " + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("reused       frames, segment, reconstruct"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("this run"), std::string::npos) << r.output;
  {
    const nlohmann::json again = ReadJson(dir_ / "report" / "report.json");
    EXPECT_DOUBLE_EQ(again["jdi_percent"].get<double>(), jdi);
    // The reused stages keep their times: the total is what the report cost, not this run.
    EXPECT_DOUBLE_EQ(again["timings_s"]["segment"].get<double>(), t["segment"].get<double>());
    EXPECT_GT(again["timings_s"]["total"].get<double>(), again["run_wall_s"].get<double>());
  }
  // The same video and report folder at other paths (moved, or copied with new times): what the
  // stages depend on is the files' contents, so nothing re-runs.
  fs::create_directories(dir_ / "moved");
  fs::copy_file(video, dir_ / "moved" / "joint.mp4");
  fs::copy(dir_ / "report", dir_ / "moved" / "report", fs::copy_options::recursive);
  r = Jointdq("run " + P("moved/joint.mp4") + " --out " + P("moved/report") + sizes);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("reused       frames, segment, reconstruct"), std::string::npos)
      << r.output;
  EXPECT_DOUBLE_EQ(ReadJson(dir_ / "moved" / "report" / "report.json")["jdi_percent"].get<double>(),
                   jdi);
  fs::remove_all(dir_ / "moved");

  // The probability mode decides with the fused JDI.
  r = Jointdq("run " + video + " --out " + P("report") + sizes +
              " --mode probability --joint-id J-1 --date 2026-06-01 --db " + db + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadJson(dir_ / "report" / "report.json")["decided_by"], "probability");

  r = Jointdq("history J-1 --no-plot --db " + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2026-06-01"), std::string::npos) << r.output;

  // A batch: one good joint (the finished folder, reused) and one missing video.
  std::ofstream(dir_ / "joints.csv") << "input,report_dir,joint_id\n"
                                     << video << ",report,J-1\n"
                                     << "missing.mp4,report2,J-2\n";
  r = Jointdq("run --manifest " + P("joints.csv") + sizes + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("2 joints, 1 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("FAILED"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.mp4: no such video or folder"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "report2" / "report.json"));

  // Without a scale there is no JDI: a clear error and no report.
  r = Jointdq("run " + video + " --out " + P("unscaled") + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(video + ": no metric scale"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "unscaled" / "report.json"));
  // Refused once the cameras were solved, before the dense surface was built.
  EXPECT_FALSE(fs::exists(dir_ / "unscaled" / "reconstruction" / "mesh.ply"));
}

// Phone photos held either way up: two thirds upright (EXIF orientation 6), a third sideways
// (1), the sensor's pixels stored alike. They are one camera, used as the sensor stored them,
// and give the JDI of the same photos all held one way. So do pictures of which a third were
// stored turned by a quarter either way (90 or 270 degrees) with the EXIF orientation that
// shows them upright, when they are stored losslessly (PNG): nothing is lost in turning them.
TEST_F(RunCliTest, PhotosHeldEitherWayUpGiveTheSameJdi) {
  const CommandResult r = Jointdq("synth --out " + P("joint") +
                                  " --seed 11 --surface parking --frames 10 --width 640 "
                                  "--height 360 --markers -q --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json scene = ReadJson(dir_ / "joint" / "scene.json");
  std::string sizes;
  for (const auto& m : scene["markers"]) {
    sizes += " --marker-size " + std::to_string(m["id"].get<int>()) + ":" +
             std::to_string(m["size_mm"].get<double>());
  }
  const std::vector<std::string> helds = {"plain", "phone", "plain_png", "turned_png"};
  for (const std::string& held : helds) {
    const bool png = held.find("png") != std::string::npos;
    fs::create_directories(dir_ / held);
    for (const auto& f : scene["frames"]) {
      const fs::path image = dir_ / "joint" / f["image"].get<std::string>();
      const fs::path out = dir_ / held / (image.stem().string() + (png ? ".png" : ".jpg"));
      const int index = std::stoi(image.stem().string());
      cv::Mat pixels = cv::imread(image.string());
      int tag = 0;
      if (held == "phone") tag = index % 3 ? 6 : 1;
      if (held == "turned_png" && index % 3 == 0) {
        // Stored a quarter counter-clockwise (shown by 6) or clockwise (shown by 8).
        const bool ccw = index % 6 == 0;
        cv::rotate(pixels, pixels, ccw ? cv::ROTATE_90_COUNTERCLOCKWISE : cv::ROTATE_90_CLOCKWISE);
        tag = ccw ? 6 : 8;
      }
      if (png) {
        cv::imwrite(out.string(), pixels);
      } else {
        cv::imwrite(out.string(), pixels, {cv::IMWRITE_JPEG_QUALITY, 95});
      }
      if (tag == 0) continue;
      auto file = Exiv2::ImageFactory::open(out.string());
      file->readMetadata();
      Exiv2::ExifData exif;
      exif["Exif.Image.Orientation"] = static_cast<uint16_t>(tag);
      file->setExifData(exif);
      file->writeMetadata();
    }
  }
  std::vector<double> jdi;
  for (const std::string& held : helds) {
    const CommandResult run =
        Jointdq("run " + P(held) + " --out " + P(held + "_report") + sizes + " -q");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    jdi.push_back(ReadJson(dir_ / (held + "_report") / "report.json")["jdi_percent"].get<double>());
  }
  std::printf(
      "JDI: JPEG held one way %.3f %%, either way up %.3f %%; PNG held one way %.3f %%, "
      "a third stored turned %.3f %%\n",
      jdi[0], jdi[1], jdi[2], jdi[3]);
  // Either way up, the frames are the same stored pixels as held one way. The plane sweep reads
  // the grey of the turned copies from the photos themselves, as it reads the photos held one
  // way, so every step sees the same pixels (before, the copies' grey made from their colour
  // was a grey level off on a third of the pixels and moved the JDI by 0.26 points).
  EXPECT_NEAR(jdi[1], jdi[0], 1e-9);
  // Turned back, the PNGs stored turned are the pixels of those stored upright. (JPEGs stored
  // turned are other pixels, compressed the other way up: 11.35 % against 10.36 %, as much as
  // the same JPEG noise without any turn moves it; docs/reconstruct.md.)
  EXPECT_NEAR(jdi[3], jdi[2], 1e-9);
  EXPECT_EQ(ReadJson(dir_ / "turned_png_report" / "reconstruction" /
                     "cameras.json")["frames"][0]["orientation"]["exif_orientation"],
            6);
  // Held either way, the frames were written as the sensor stored them into the report's
  // frames folder (a viewer would turn two thirds of them), and what was seen in them (the
  // colour-masked frames) is in the same orientation.
  const fs::path report = dir_ / "phone_report";
  EXPECT_EQ(cv::imread((report / "frames" / "0001.png").string()).size(), cv::Size(640, 360));
  EXPECT_EQ(cv::imread((report / "colored" / "0001.png").string()).size(), cv::Size(640, 360));
  const nlohmann::json cams = ReadJson(report / "reconstruction" / "cameras.json");
  EXPECT_EQ(cams["intrinsics"]["width"], 640);
  for (const auto& f : cams["frames"]) {
    EXPECT_EQ(f["orientation"]["turned_cw_deg"], 0) << f;
    EXPECT_TRUE(f["orientation"]["rewritten"].get<bool>()) << f;
  }
  EXPECT_EQ(cams["frames"][1]["orientation"]["exif_orientation"], 6);
}

// Files left under `dir` (regular files, at any depth).
std::vector<fs::path> FilesUnder(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_regular_file()) out.push_back(it->path());
  }
  return out;
}

// A full disk, a read-only folder and a report folder removed during the run: each a one-line
// error and exit 1, no half-written file, and once there is room again the re-run finishes from
// the stages that had finished. The disks are small tmpfs mounts (root only, as in CI).
TEST_F(RunCliTest, FullDiskReadOnlyAndRemovedFolders) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a tmpfs needs root";
  const std::string sizes = RenderJoint("joint", "--frames 10 --width 640 --height 360");
  const std::string video = P("joint/video.mp4");
  auto mount = [&](const std::string& name, const std::string& options) {
    fs::create_directories(dir_ / name);
    const CommandResult m =
        jointdq::testing::RunCommand("mount -t tmpfs -o " + options + " tmpfs " + P(name));
    return m.exit_code == 0;
  };
  struct Unmount {
    std::vector<std::string> points;
    ~Unmount() {
      for (const std::string& p : points) (void)jointdq::testing::RunCommand("umount " + p);
    }
  } unmount;
  auto expect_one_line_error = [](const CommandResult& r, const std::string& words) {
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(words), std::string::npos) << r.output;
    std::istringstream lines(r.output);
    int errors = 0;
    for (std::string line; std::getline(lines, line);)
      errors += line.rfind("jointdq: error", 0) == 0;
    EXPECT_EQ(errors, 1) << r.output;
  };
  auto expect_no_partial_files = [](const fs::path& dir) {
    for (const fs::path& f : FilesUnder(dir)) {
      EXPECT_EQ(f.string().find(".tmp"), std::string::npos) << f;
      EXPECT_NE(f.filename(), "report.json") << f;
    }
  };

  // 2 MB: full while the keyframes (3.9 MB) are written.
  // Root without the right to mount (a restricted container) cannot make the disks.
  if (!mount("tiny", "size=2m")) GTEST_SKIP() << "cannot mount a tmpfs here";
  unmount.points.push_back(P("tiny"));
  CommandResult r = Jointdq("run " + video + " --out " + P("tiny/report") + sizes + " -q");
  expect_one_line_error(r, "the disk is full");
  expect_no_partial_files(dir_ / "tiny");

  // 6 MB: the keyframes fit, the colour-masked frames (3.9 MB more) do not. Then room again: the
  // re-run reuses the keyframes and finishes.
  ASSERT_TRUE(mount("small", "size=6m"));
  unmount.points.push_back(P("small"));
  r = Jointdq("run " + video + " --out " + P("small/report") + sizes + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("disk is full"), std::string::npos) << r.output;
  expect_no_partial_files(dir_ / "small");
  EXPECT_TRUE(fs::exists(dir_ / "small" / "report" / "frames" / "0009.png"));
  ASSERT_EQ(jointdq::testing::RunCommand("mount -o remount,size=400m " + P("small")).exit_code, 0);
  // The re-run records the inspection under a hostile joint id and site: HTML, quotes, a
  // path, a newline, a site of 10 kB. The history keeps them as given, and nothing is written
  // outside the report folder and the database.
  const std::string id = "<script>alert(1)</script>'\"../../escaped/J 1";
  const std::string site = "Main St\n<img src=x onerror=alert(2)>" + std::string(10000, 's');
  const std::string db = P("small/history.sqlite");
  auto quoted = [](const std::string& v) {
    std::string q = "'";
    for (char c : v) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  // A joint id of 10 kB is refused up front.
  r = Jointdq("run " + video + " --out " + P("small/report") + sizes + " --joint-id " +
              std::string(10000, 'j') + " --db " + db);
  expect_one_line_error(r, "joint id is longer than 200 characters");
  EXPECT_FALSE(fs::exists(db));
  std::vector<fs::path> before;
  for (const auto& e : fs::recursive_directory_iterator(dir_)) before.push_back(e.path());
  r = Jointdq("run " + video + " --out " + P("small/report") + sizes + " --joint-id " + quoted(id) +
              " --site " + quoted(site) + " --date 2026-05-01 --db " + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("reused       frames"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "small" / "report" / "report.json"));
  const nlohmann::json joint = ReadJson(dir_ / "small" / "report" / "report.json")["joint"];
  EXPECT_EQ(joint["id"], id);
  EXPECT_EQ(joint["site"], site);
  for (const auto& e : fs::recursive_directory_iterator(dir_)) {
    if (std::find(before.begin(), before.end(), e.path()) != before.end()) continue;
    const std::string p = e.path().string();
    EXPECT_TRUE(p.rfind(P("small/report"), 0) == 0 || p.rfind(db, 0) == 0) << p;
  }
  r = Jointdq("history " + quoted(id) + " --no-plot --db " + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2026-05-01"), std::string::npos) << r.output;

  // A read-only file system.
  ASSERT_TRUE(mount("readonly", "ro,size=1m"));
  unmount.points.push_back(P("readonly"));
  r = Jointdq("run " + video + " --out " + P("readonly/report") + sizes + " -q");
  expect_one_line_error(r, "Read-only file system");
  EXPECT_TRUE(FilesUnder(dir_ / "readonly").empty());

  // The report folder removed while the frames are segmented (the run in the background: its
  // output to a file, so that RunCommand does not wait for it).
  const fs::path removed = dir_ / "removed";
  const std::string log = P("removed.log");
  ASSERT_EQ(jointdq::testing::RunCommand("(" + std::string(JOINTDQ_EXE) + " run " + video +
                                         " --out " + removed.string() + sizes + " -q > " + log +
                                         " 2>&1; echo \"rc=$?\" >> " + log + ") > /dev/null 2>&1 &")
                .exit_code,
            0);
  for (int i = 0; i < 600 && !fs::exists(removed / "masks"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  fs::remove_all(removed);
  std::string text;
  for (int i = 0; i < 1200 && text.find("rc=") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::ifstream in(log);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  EXPECT_NE(text.find("rc=1"), std::string::npos) << text;
  EXPECT_NE(text.find("does not exist"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(removed / "report.json"));
}

// Videos as phones record them, made by ffmpeg from a synthetic joint: portrait (rotation
// metadata), HEVC, variable frame rate, an audio track, and all at once at 1080p and 60 fps.
// Each is decoded upright and reconstructed (the cameras and the scale; bench/phone_videos.sh
// takes each, and a 4K one, through the whole of jointdq run).
TEST_F(RunCliTest, PhoneVideosAreDecodedUprightAndReconstructed) {
  if (jointdq::testing::RunCommand("command -v ffmpeg").exit_code != 0) {
    GTEST_SKIP() << "ffmpeg is not installed (scripts/install-deps.sh)";
  }
  const std::string sizes = RenderJoint("joint", "--frames 10 --width 640 --height 360");
  const std::string src = P("joint/video.mp4");
  const std::string ff = "ffmpeg -loglevel error -y -i " + src + " ";
  const std::string sine = "-f lavfi -i sine=frequency=440:sample_rate=48000 -shortest ";
  const std::string vfr = "setpts='(N+0.4*eq(mod(N,3),1))/(30*TB)'";
  struct Variant {
    std::string name, make;
    int width, height, rotation;
  };
  const std::vector<Variant> variants = {
      {"portrait", ff + "-c copy -metadata:s:v:0 rotate=90 " + P("portrait.mp4"), 360, 640, 90},
      {"hevc",
       ff + "-c:v libx265 -x265-params log-level=error -crf 18 -tag:v hvc1 " + P("hevc.mp4"), 640,
       360, 0},
      {"vfr", ff + "-vf \"" + vfr + "\" -fps_mode passthrough -c:v libx264 -crf 18 " + P("vfr.mp4"),
       640, 360, 0},
      {"audio", ff + sine + "-c:v copy -c:a aac " + P("audio.mp4"), 640, 360, 0},
      {"all",
       ff + sine + "-vf \"scale=1920:1080,fps=60," + vfr +
           "\" -fps_mode passthrough -c:v libx265 -x265-params log-level=error -crf 20 -tag:v "
           "hvc1 -c:a aac " +
           P("all-unrotated.mp4") + " && ffmpeg -loglevel error -y -i " + P("all-unrotated.mp4") +
           " -c copy -metadata:s:v:0 rotate=90 " + P("all.mp4"),
       1080, 1920, 90}};
  for (const Variant& v : variants) {
    const CommandResult made = jointdq::testing::RunCommand(v.make);
    ASSERT_EQ(made.exit_code, 0) << v.name << ": " << made.output;
    const fs::path out = dir_ / ("recon-" + v.name);
    const CommandResult r = Jointdq("reconstruct " + P(v.name + ".mp4") + " --out " + out.string() +
                                    sizes + " --keyframes 8 --no-dense -q");
    ASSERT_EQ(r.exit_code, 0) << v.name << ": " << r.output;
    const nlohmann::json recon = ReadJson(out / "recon.json");
    EXPECT_GE(recon["frames_registered"].get<int>(), 7) << v.name;
    EXPECT_EQ(recon["scale"]["source"], "markers") << v.name;
    const nlohmann::json cams = ReadJson(out / "cameras.json");
    EXPECT_EQ(cams["intrinsics"]["width"], v.width) << v.name;
    EXPECT_EQ(cams["intrinsics"]["height"], v.height) << v.name;
    const int rotation = cams["frames"][0]["orientation"].value("video_rotation_deg", 0);
    EXPECT_EQ(rotation, v.rotation) << v.name;
  }
}

TEST_F(RunCliTest, BadInputIsRefusedWithoutTouchingFiles) {
  auto expect_error = [&](const std::string& args, const std::string& part) {
    const CommandResult r = Jointdq(args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(part), std::string::npos) << args << "\n" << r.output;
  };
  expect_error("run " + P("nothing.mp4") + " --out " + P("r"), "no such video or folder");
  fs::create_directories(dir_ / "empty");
  expect_error("run " + P("empty") + " --out " + P("empty"), "is the input folder");
  std::ofstream(dir_ / "notes.txt") << "my notes\n";
  fs::create_directories(dir_ / "frames");
  std::ofstream(dir_ / "frames" / "a.txt") << "x";
  expect_error("run " + P("frames") + " --out " + P("."), "holds no earlier jointdq report");
  std::stringstream notes;
  notes << std::ifstream(dir_ / "notes.txt").rdbuf();
  EXPECT_EQ(notes.str(), "my notes\n");
  EXPECT_FALSE(fs::exists(dir_ / ".jointdq"));
  expect_error("run " + P("frames") + " --out " + P("r") + " --date 2026-02-30", "2026-02-30");
  expect_error("run " + P("frames") + " --out " + P("r") + " --marker-mm 40 --assume-length-mm 500",
               "not both");
  expect_error("run " + P("frames") + " --out " + P("r") + " --marker-size 7", "expected ID:MM");
  expect_error("run --out " + P("r"), "give a VIDEO or IMAGE_DIR");
  std::ofstream(dir_ / "bad.csv") << "input,out,colour\nx,y,z\n";
  expect_error("run --manifest " + P("bad.csv"), "unknown column 'colour'");
  // A folder without images.
  expect_error("run " + P("frames") + " --out " + P("r"), "no images");
  EXPECT_FALSE(fs::exists(dir_ / "r"));  // the folder this run made is gone again
  // A file that is not a video.
  std::ofstream(dir_ / "broken.mp4") << "not a video";
  expect_error("run " + P("broken.mp4") + " --out " + P("r2"), "broken.mp4");
  EXPECT_FALSE(fs::exists(dir_ / "r2"));
  // A model file that is not one: refused before any frame is extracted.
  ASSERT_EQ(
      Jointdq("synth --out " + P("sweep") + " --frames 3 --width 320 --height 180 -q").exit_code,
      0);
  std::ofstream(dir_ / "truncated.pt") << "PK\x03\x04 not a whole archive";
  expect_error("run " + P("sweep/images") + " --out " + P("r3") + " --marker-mm 40 --model " +
                   P("truncated.pt"),
               "truncated.pt: not a jointdq model file");
  EXPECT_FALSE(fs::exists(dir_ / "r3"));
}

TEST_F(RunCliTest, DemoRunsWithDefaults) {
  const CommandResult r = Jointdq("demo --out " + P("demo") + " --frames 12 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ground truth   JDI"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("report.html"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "demo" / "report" / "report.json"));
  EXPECT_TRUE(fs::exists(dir_ / "demo" / "history.sqlite"));
  // The cameras' height above the slab is reported, against the rendered cameras' (camera
  // centre z = -R^T t), and a warning comes exactly when its median is above 550 mm.
  const nlohmann::json report = ReadJson(dir_ / "demo" / "report" / "report.json");
  const nlohmann::json scene = ReadJson(dir_ / "demo" / "joint" / "scene.json");
  std::vector<double> truth_z;
  for (const auto& f : scene["frames"]) {
    const auto& m = f["cam_from_world"];
    double z = 0;
    for (int i = 0; i < 3; ++i) z -= m[i][2].get<double>() * m[i][3].get<double>();
    truth_z.push_back(z);
  }
  std::sort(truth_z.begin(), truth_z.end());
  const double truth_median = truth_z[truth_z.size() / 2];
  const double height = report["camera_height_mm"]["median"].get<double>();
  EXPECT_NEAR(height, truth_median, 0.03 * truth_median);
  bool warned = false;
  for (const auto& w : report["warnings"]) {
    warned = warned || w.get<std::string>().find("above the slab") != std::string::npos;
  }
  EXPECT_EQ(warned, height > 550) << height;
}

}  // namespace
