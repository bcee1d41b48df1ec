#include <catch2/catch.hpp>
#include <filesystem>

#include "config/config.hpp"
#include "io/test_files.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using travd::TravdConfig;
using travd::test::input_error_message;

namespace {

const std::string kSource = "test.toml";

std::string error_for(const std::string& text) {
  return input_error_message([&] { travd::parse_config(text, kSource); });
}

// "test.toml:LINE: key 'KEY': " opens the message.
std::string prefix(int line, const std::string& key) {
  return kSource + ":" + std::to_string(line) + ": key '" + key + "': ";
}

void check_defaults(const TravdConfig& c) {
  const TravdConfig d;
  CHECK(c.normals.window_m == d.normals.window_m);
  CHECK(c.normals.min_half_window_px == d.normals.min_half_window_px);
  CHECK(c.normals.max_half_window_px == d.normals.max_half_window_px);
  CHECK(c.normals.min_valid_fraction == d.normals.min_valid_fraction);
  CHECK(c.normals.discontinuity_jump_m_at_1m == d.normals.discontinuity_jump_m_at_1m);
  CHECK(c.normals.min_depth_m == d.normals.min_depth_m);
  CHECK(c.normals.max_depth_m == d.normals.max_depth_m);
  CHECK(c.grid.cell_m == d.grid.cell_m);
  CHECK(c.grid.skip_odd_rows_min_rows_per_cell == d.grid.skip_odd_rows_min_rows_per_cell);
  CHECK(c.label.robot_height_m == d.label.robot_height_m);
  CHECK(c.label.max_step_m == d.label.max_step_m);
  CHECK(c.label.step_radius_m == d.label.step_radius_m);
  CHECK(c.label.max_slope_deg == d.label.max_slope_deg);
  CHECK(c.label.slope_filter_arm_cells == d.label.slope_filter_arm_cells);
  CHECK(c.label.min_points_per_cell == d.label.min_points_per_cell);
  CHECK(c.fuse.min_probability == d.fuse.min_probability);
  CHECK(c.fuse.max_probability == d.fuse.max_probability);
  CHECK(c.fuse.unknown_band == d.fuse.unknown_band);
  CHECK(c.fuse.min_range_m == d.fuse.min_range_m);
  CHECK(c.replay.max_gravity_disagreement_deg == d.replay.max_gravity_disagreement_deg);
  CHECK(c.replay.max_time_difference_s == d.replay.max_time_difference_s);
  // Every other key, through the one writer that prints them all.
  CHECK(travd::to_toml(c) == travd::to_toml(d));
}

}  // namespace

TEST_CASE("an empty config gives the struct defaults", "[config]") {
  check_defaults(travd::parse_config("", kSource));
  check_defaults(travd::parse_config("# nothing\n[label]\n", kSource));
}

TEST_CASE("values given override defaults, the rest stay", "[config]") {
  const TravdConfig c = travd::parse_config(
      "[grid]\n"
      "cell_m = 0.05\n"
      "skip_odd_rows_min_rows_per_cell = 4\n"
      "[label]\n"
      "max_step_m = 0.08\n"
      "robot_height_m = 1   # an integer is fine for a float key\n"
      "slope_filter_arm_cells = 2\n"
      "[fuse]\n"
      "max_probability = 0.9\n"
      "[replay]\n"
      "max_time_difference_s = 0.02\n",
      kSource);
  CHECK(c.grid.cell_m == 0.05);
  CHECK(c.grid.skip_odd_rows_min_rows_per_cell == 4);
  CHECK(c.label.max_step_m == 0.08);
  CHECK(c.label.robot_height_m == 1.0);
  CHECK(c.label.slope_filter_arm_cells == 2);
  CHECK(c.fuse.max_probability == 0.9);
  CHECK(c.replay.max_time_difference_s == 0.02);
  CHECK(c.label.max_slope_deg == TravdConfig{}.label.max_slope_deg);
  CHECK(c.normals.window_m == TravdConfig{}.normals.window_m);
}

TEST_CASE("dotted keys and inline tables are the same tables", "[config]") {
  const TravdConfig c = travd::parse_config("label.max_step_m = 0.05\nfuse = { unknown_band = 0.2 }\n", kSource);
  CHECK(c.label.max_step_m == 0.05);
  CHECK(c.fuse.unknown_band == 0.2);
}

TEST_CASE("unknown tables and keys are refused", "[config]") {
  CHECK_THAT(error_for("[label]\nmax_step_m = 0.1\n\n[labels]\nx = 1\n"),
             StartsWith(kSource + ":4: ") && Contains("unknown table '[labels]'"));
  CHECK_THAT(error_for("[label]\nmax_step_m = 0.1\nmax_stpe_m = 0.1\n"),
             StartsWith(prefix(3, "label.max_stpe_m")) && Contains("unknown key") && Contains("max_step_m"));
  CHECK_THAT(error_for("cell_m = 0.04\n"), StartsWith(prefix(1, "cell_m")) && Contains("not inside a table"));
  CHECK_THAT(error_for("[grid.sub]\nx = 1\n"), StartsWith(prefix(1, "grid.sub")) && Contains("unknown key"));
  CHECK_THAT(error_for("[[grid]]\ncell_m = 0.04\n"), StartsWith(prefix(1, "grid")) && Contains("expected a table"));
  // The first error in the file is the one reported, whatever the key order.
  CHECK_THAT(error_for("[label]\nzzz = 1\naaa = 2\n"), StartsWith(prefix(2, "label.zzz")));
}

TEST_CASE("wrong value types are refused", "[config]") {
  CHECK_THAT(error_for("[label]\nslope_filter_arm_cells = 1.0\n"),
             StartsWith(prefix(2, "label.slope_filter_arm_cells")) && Contains("expected an integer, got a float"));
  CHECK_THAT(error_for("[label]\n\nmax_step_m = \"0.1\"\n"),
             StartsWith(prefix(3, "label.max_step_m")) && Contains("expected a number, got a string"));
  CHECK_THAT(error_for("[grid]\ncell_m = true\n"), StartsWith(prefix(2, "grid.cell_m")) && Contains("a boolean"));
  CHECK_THAT(error_for("[grid]\ncell_m = [0.04]\n"), StartsWith(prefix(2, "grid.cell_m")) && Contains("an array"));
  CHECK_THAT(error_for("[normals]\nmax_half_window_px = \"12\"\n"),
             StartsWith(prefix(2, "normals.max_half_window_px")) && Contains("got a string"));
}

TEST_CASE("out-of-range values are refused with the range", "[config]") {
  struct Case {
    std::string table, key, value, range;
  };
  const std::vector<Case> cases = {
      {"grid", "cell_m", "0.6", "[0.005, 0.5]"},
      {"grid", "cell_m", "0.004", "[0.005, 0.5]"},
      {"grid", "skip_odd_rows_min_rows_per_cell", "65", "[0, 64]"},
      {"grid", "skip_odd_rows_min_rows_per_cell", "-1", "[0, 64]"},
      {"label", "max_slope_deg", "0", "(0.0, 89.0]"},
      {"label", "max_slope_deg", "90", "(0.0, 89.0]"},
      {"label", "max_step_m", "-0.1", "(0.0, 1.0]"},
      {"label", "min_points_per_cell", "0", "[1, 100000]"},
      {"label", "slope_filter_arm_cells", "-1", "[0, 8]"},
      {"fuse", "min_probability", "0.5", "(0.0, 0.5)"},
      {"fuse", "min_probability", "0", "(0.0, 0.5)"},
      {"fuse", "max_probability", "1.0", "(0.5, 1.0)"},
      {"fuse", "max_probability", "0.5", "(0.5, 1.0)"},
      {"fuse", "unknown_band", "0.5", "[0.0, 0.5)"},
      {"normals", "min_half_window_px", "0", "[1, 16]"},
      {"normals", "max_half_window_px", "17", "[1, 16]"},
      {"normals", "max_depth_m", "10.5", "(0.05, 10.0]"},
      {"normals", "min_valid_fraction", "1.5", "(0.0, 1.0]"},
      {"normals", "window_m", "nan", "[0.01, 0.5]"},
      {"normals", "window_m", "inf", "[0.01, 0.5]"},
      {"replay", "max_time_difference_s", "2", "[0.0, 1.0]"},
      {"replay", "max_gravity_disagreement_deg", "0", "(0.0, 180.0]"},
  };
  for (const Case& c : cases) {
    INFO(c.table << "." << c.key << " = " << c.value);
    CHECK_THAT(error_for("# comment\n[" + c.table + "]\n" + c.key + " = " + c.value + "\n"),
               StartsWith(prefix(3, c.table + "." + c.key)) && Contains("must be in " + c.range));
  }
  // Units are named.
  CHECK_THAT(error_for("[label]\nmax_step_m = 2\n"), Contains("(0.0, 1.0] m, got 2.0"));
}

TEST_CASE("relations between keys are checked at the key the file sets", "[config]") {
  CHECK_THAT(error_for("[normals]\nmin_half_window_px = 14\n"),
             StartsWith(prefix(2, "normals.min_half_window_px")) && Contains("must be <= normals.max_half_window_px (12)"));
  CHECK_THAT(error_for("[normals]\nmax_half_window_px = 4\nmin_half_window_px = 5\n"),
             StartsWith(prefix(3, "normals.min_half_window_px")));
  CHECK_THAT(error_for("[normals]\n\nmax_depth_m = 0.3\n"),
             StartsWith(prefix(3, "normals.max_depth_m")) && Contains("must be < normals.max_depth_m"));
  CHECK_THAT(error_for("[normals]\nmin_depth_m = 5\n"), StartsWith(prefix(2, "normals.min_depth_m")));
  CHECK_THAT(error_for("[label]\nstep_radius_m = 0.7\n"),
             StartsWith(prefix(2, "label.step_radius_m")) && Contains("16 * grid.cell_m"));
  CHECK_THAT(error_for("[grid]\ncell_m = 0.005\n"), StartsWith(prefix(2, "grid.cell_m")) && Contains("step_radius_m"));
  CHECK_THAT(error_for("[fuse]\nunknown_band = 0.48\n"),
             StartsWith(prefix(2, "fuse.unknown_band")) && Contains("no cell can become non-traversable"));
  CHECK_THAT(error_for("[fuse]\nmin_probability = 0.45\n"),
             StartsWith(prefix(2, "fuse.min_probability")) && Contains("no cell can become traversable"));
  // Relations that hold pass.
  CHECK(travd::parse_config("[normals]\nmin_half_window_px = 12\n", kSource).normals.min_half_window_px == 12);
}

TEST_CASE("TOML syntax errors give the line", "[config]") {
  CHECK_THAT(error_for("[label]\nmax_step_m = 0.1\nrobot_height_m = = 2\n"),
             StartsWith(kSource + ":3: ") && Contains("TOML syntax error"));
  CHECK_THAT(error_for("[label\n"), StartsWith(kSource + ":1: ") && Contains("TOML syntax error"));
  CHECK_THAT(error_for("[label]\nmax_step_m = 0.1\nmax_step_m = 0.2\n"), StartsWith(kSource + ":3: "));
}

TEST_CASE("to_toml writes every key and reads back to the same values", "[config]") {
  TravdConfig c;
  c.normals.window_m = 0.07;
  c.normals.max_half_window_px = 9;
  c.grid.cell_m = 0.03;
  c.grid.skip_odd_rows_min_rows_per_cell = 5;
  c.label.max_slope_deg = 20.5;
  c.label.min_points_per_cell = 3;
  c.fuse.unknown_band = 0.05;
  c.replay.max_gravity_disagreement_deg = 1.0 / 3.0;  // not short in decimal
  const std::string text = travd::to_toml(c);
  for (const std::string& key : travd::config_keys()) {
    const std::string name = key.substr(key.find('.') + 1);
    INFO(key);
    CHECK_THAT(text, Contains("\n" + name + " = "));
  }
  const TravdConfig back = travd::parse_config(text, "roundtrip.toml");
  CHECK(back.normals.window_m == 0.07);
  CHECK(back.normals.max_half_window_px == 9);
  CHECK(back.grid.cell_m == 0.03);
  CHECK(back.grid.skip_odd_rows_min_rows_per_cell == 5);
  CHECK(back.label.max_slope_deg == 20.5);
  CHECK(back.label.min_points_per_cell == 3);
  CHECK(back.fuse.unknown_band == 0.05);
  CHECK(back.replay.max_gravity_disagreement_deg == 1.0 / 3.0);
  CHECK(travd::to_toml(back) == text);
  // Engine: 24 numeric keys (grid.skip_odd_rows_min_rows_per_cell the latest) plus the
  // two label switches and fuse.height_rules; daemon tables: 67 more (with [pose]'s three
  // odometry plausibility limits); [odometry]: 28 (normal_keep_stage_within_deg the latest).
  CHECK(travd::config_keys().size() == 122);
}

TEST_CASE("to_toml escapes every control character a string can hold, DEL included", "[config]") {
  // Found with fuzz_config's round-trip property (tests/fuzz): "\u007f" is a valid TOML escape, so a
  // string can hold DEL, and to_toml printed it raw, which TOML forbids:
  // `travd check-config --print` wrote a file the loader then refused.
  const std::string text = "[replay]\nsequence_dir = \"a\\u007fb\\u0001c\\td\"\n";
  const TravdConfig c = travd::parse_config(text, "del.toml");
  REQUIRE(c.replay.sequence_dir == "a\x7f" "b\x01" "c\td");
  const std::string printed = travd::to_toml(c);
  CHECK_THAT(printed, Contains("sequence_dir = \"a\\u007fb\\u0001c\\td\""));
  CHECK(travd::parse_config(printed, "printed.toml").replay.sequence_dir == c.replay.sequence_dir);
}

TEST_CASE("load_config names a missing file", "[config]") {
  const std::string missing = "/nonexistent/travd.toml";
  CHECK_THAT(input_error_message([&] { travd::load_config(missing); }), StartsWith(missing + ": "));
}

TEST_CASE("load_config reports errors under the file's path", "[config]") {
  travd::test::TempDir tmp;
  const std::string path = tmp.write("bad.toml", "[grid]\ncell_m = 9\n");
  CHECK_THAT(input_error_message([&] { travd::load_config(path); }), StartsWith(path + ":2: key 'grid.cell_m': "));
}

TEST_CASE("every shipped config file loads", "[config]") {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(TRAVD_CONFIG_DIR)) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path().string());
  }
  REQUIRE(files.size() >= 2);  // default.toml and demo.toml at least
  for (const std::string& file : files) {
    INFO(file);
    CHECK_NOTHROW(travd::load_config(file));
    // The daemon's configs are ones `travd run` starts from; default.toml
    // (every key at its default) has the replay source without a sequence.
    if (std::filesystem::path(file).filename() == "default.toml") {
      CHECK_THAT(input_error_message([&] { travd::load_daemon_config(file); }),
                 StartsWith(file + ":") && Contains("key 'replay.sequence_dir': replay.sequence_dir must name"));
    } else {
      CHECK_NOTHROW(travd::load_daemon_config(file));
    }
  }
}

TEST_CASE("config/default.toml documents every key at its default", "[config]") {
  const std::string path = std::string(TRAVD_CONFIG_DIR) + "/default.toml";
  check_defaults(travd::load_config(path));
  const std::string text = travd::test::read_file(path);
  for (const std::string& key : travd::config_keys()) {
    const std::string name = key.substr(key.find('.') + 1);
    INFO(key);
    // Written out (not left to the default), with a comment above it.
    CHECK_THAT(text, Contains("\n" + name + " = "));
  }
}

TEST_CASE("daemon tables: values, choices, octal modes and hex ids", "[config]") {
  const TravdConfig c = travd::parse_config(
      "[daemon]\nsource = \"kinect\"\ngravity = \"imu\"\ngravity_fallback = \"kinect\"\nframe_pool_slots = 12\n"
      "[threads]\nnormals_cpu = 1\nnormals_fifo_priority = 50\n"
      "[can]\ninterface = \"vcan0\"\nquaternion_id = 0x022\nimu_axes_in_camera = \"z,-x,-y\"\n"
      "[pose]\nsource = \"udp\"\nudp_port = 5000\ncamera_z_m = 0.4\n"
      "[shm]\nname = \"/robot_map\"\nmode = 0o600\nwidth_cells = 256\n"
      "[udp]\nenabled = true\nport = 6000\ndecimation = 3\n"
      "[status]\nsocket_path = \"/tmp/s.sock\"\nsocket_mode = 0o600\n",
      kSource);
  CHECK(c.daemon.source == travd::DepthSourceKind::kKinect);
  CHECK(c.daemon.gravity == travd::GravitySourceKind::kImu);
  CHECK(c.daemon.gravity_fallback == travd::GravityFallback::kKinect);
  CHECK(c.daemon.frame_pool_slots == 12);
  CHECK(c.threads.normals_cpu == 1);
  CHECK(c.threads.normals_fifo_priority == 50);
  CHECK(c.threads.label_cpu == -1);
  CHECK(c.can.interface_name == "vcan0");
  CHECK(c.can.xsens.quaternion_id == 0x22);
  CHECK(c.can.gravity.imu_to_camera_rotation == travd::rotation_from_axes("z,-x,-y", "k"));
  CHECK(c.pose.source == travd::pose::PoseSourceKind::kUdp);
  CHECK(c.pose.udp_port == 5000);
  CHECK(c.pose.mount.camera_z_m == 0.4);
  CHECK(c.shm.name == "/robot_map");
  CHECK(c.shm.mode == 0600);
  CHECK(c.shm.width_cells == 256);
  CHECK(c.udp.enabled);
  CHECK(c.udp.port == 6000);
  CHECK(c.udp.decimation == 3);
  CHECK(c.status.socket_mode == 0600);
  // Modes are written back in octal, and read back the same.
  const std::string text = travd::to_toml(c);
  CHECK_THAT(text, Contains("\nmode = 0o600\n"));
  CHECK(travd::to_toml(travd::parse_config(text, "back.toml")) == text);
}

TEST_CASE("daemon tables refuse bad choices, names, axes and combinations", "[config]") {
  CHECK_THAT(error_for("[daemon]\n\nsource = \"usb\"\n"),
             StartsWith(prefix(3, "daemon.source")) && Contains("one of \"replay\", \"kinect\"") && Contains("\"usb\""));
  CHECK_THAT(error_for("[pose]\nsource = 3\n"), StartsWith(prefix(2, "pose.source")) && Contains("expected a string"));
  CHECK_THAT(error_for("[shm]\nname = \"travd_map\"\n"), StartsWith(prefix(2, "shm.name")) && Contains("'/name'"));
  CHECK_THAT(error_for("[shm]\nname = \"/a/b\"\n"), StartsWith(prefix(2, "shm.name")));
  CHECK_THAT(error_for("[shm]\nmode = 0o1777\n"),
             StartsWith(prefix(2, "shm.mode")) && Contains("0o1777") && Contains("permission bits"));
  CHECK_THAT(error_for("[can]\nacceleration_id = 0x800\n"), StartsWith(prefix(2, "can.acceleration_id")));
  CHECK_THAT(error_for("[can]\nimu_axes_in_camera = \"x,x,z\"\n"),
             StartsWith(prefix(2, "can.imu_axes_in_camera")) && Contains("each of x, y, z once"));
  CHECK_THAT(error_for("[can]\nimu_axes_in_camera = \"x,y\"\n"), StartsWith(prefix(2, "can.imu_axes_in_camera")));
  CHECK_THAT(error_for("[kinect]\naccel_axes_in_camera = \"-x,y,z\"\n"),
             StartsWith(prefix(2, "kinect.accel_axes_in_camera")) && Contains("reflection"));
  CHECK_THAT(error_for("[can]\ninterface = \"\"\n"), StartsWith(prefix(2, "can.interface")) && Contains("empty"));
  CHECK_THAT(error_for("[threads]\nfuse_fifo_priority = 100\n"), StartsWith(prefix(2, "threads.fuse_fifo_priority")));
  CHECK_THAT(error_for("[daemon]\nframe_pool_slots = 2\n"), StartsWith(prefix(2, "daemon.frame_pool_slots")));
  // Relations: reported at the key the file sets.
  CHECK_THAT(error_for("[daemon]\nsource = \"kinect\"\n"),
             StartsWith(prefix(2, "daemon.source")) && Contains("daemon.gravity = \"replay\""));
  CHECK_THAT(error_for("[daemon]\nsource = \"kinect\"\ngravity = \"kinect\"\n[pose]\nsource = \"replay\"\n"),
             StartsWith(prefix(5, "pose.source")) && Contains("needs daemon.source = \"replay\""));
  CHECK_THAT(error_for("[daemon]\ngravity_fallback = \"kinect\"\n"),
             StartsWith(prefix(2, "daemon.gravity_fallback")));
  CHECK_THAT(error_for("[kinect]\ninitial_backoff_s = 10\nmax_backoff_s = 5\n"),
             StartsWith(prefix(2, "kinect.initial_backoff_s")));
}

TEST_CASE("string keys refuse what the daemon would refuse or cut short when it opens them", "[config]") {
  // A NUL in any string: the C call would stop there and use another name.
  CHECK_THAT(error_for("[shm]\nname = \"/travd\\u0000map\"\n"),
             StartsWith(prefix(2, "shm.name")) && Contains("NUL") && Contains("\\u0000"));
  CHECK_THAT(error_for("[replay]\nsequence_dir = \"a\\u0000b\"\n"), StartsWith(prefix(2, "replay.sequence_dir")));
  CHECK_THAT(error_for("[udp]\nhost = \"127.0.0.1\\u0000x\"\n"), StartsWith(prefix(2, "udp.host")) && Contains("NUL"));
  // The status socket's path fits sockaddr_un: 107 bytes and its NUL.
  const std::string path107 = "/tmp/" + std::string(102, 's');
  CHECK(travd::parse_config("[status]\nsocket_path = \"" + path107 + "\"\n", kSource).status.socket_path == path107);
  CHECK_THAT(error_for("[status]\nsocket_path = \"" + path107 + "x\"\n"),
             StartsWith(prefix(2, "status.socket_path")) && Contains("1..107 bytes") && Contains("got 108"));
  CHECK_THAT(error_for("[status]\nsocket_path = \"\"\n"), StartsWith(prefix(2, "status.socket_path")));
  // Hosts are numeric (no DNS at start-up), for the sender and the receiver.
  const TravdConfig numeric =
      travd::parse_config("[udp]\nhost = \"::1\"\n[pose]\nudp_listen_host = \"0.0.0.0\"\n", kSource);
  CHECK(numeric.udp.host == "::1");
  CHECK(numeric.pose.udp_listen_host == "0.0.0.0");
  CHECK_THAT(error_for("[udp]\nhost = \"motor.local\"\n"),
             StartsWith(prefix(2, "udp.host")) && Contains("not a numeric IPv4/IPv6 address") &&
                 Contains("'motor.local'"));
  CHECK_THAT(error_for("[pose]\nudp_listen_host = \"localhost\"\n"),
             StartsWith(prefix(2, "pose.udp_listen_host")) && Contains("not a numeric"));
  CHECK_THAT(error_for("[udp]\nhost = \"\"\n"), StartsWith(prefix(2, "udp.host")) && Contains("empty"));
  // A CAN interface name fits ifreq: 15 characters and its NUL.
  CHECK(travd::parse_config("[can]\ninterface = \"can012345678901\"\n", kSource).can.interface_name.size() == 15);
  CHECK_THAT(error_for("[can]\ninterface = \"can0123456789012\"\n"),
             StartsWith(prefix(2, "can.interface")) && Contains("1..15 characters"));
}

TEST_CASE("the daemon's config also needs what only the daemon uses", "[config]") {
  const auto daemon_error = [](const std::string& text) {
    return input_error_message([&] { travd::parse_daemon_config(text, kSource); });
  };
  // The offline commands take their sequence on the command line ...
  CHECK(travd::parse_config("[daemon]\nsource = \"replay\"\n", kSource).replay.sequence_dir.empty());
  // ... the daemon's replay source from the file: refused at the key the file sets.
  CHECK_THAT(daemon_error("[label]\nmax_step_m = 0.1\n[daemon]\nsource = \"replay\"\n"),
             StartsWith(prefix(4, "daemon.source")) && Contains("replay.sequence_dir must name a TUM-layout sequence"));
  CHECK_THAT(daemon_error("[replay]\nsequence_dir = \"\"\n[daemon]\nsource = \"replay\"\n"),
             StartsWith(prefix(2, "replay.sequence_dir")));
  // Setting neither: the default source, so the file alone is named.
  CHECK_THAT(daemon_error(""), StartsWith(kSource + ": key 'replay.sequence_dir': "));
  CHECK(travd::parse_daemon_config("[replay]\nsequence_dir = \"seq\"\n", kSource).replay.sequence_dir == "seq");
  // A live camera needs no sequence.
  CHECK_NOTHROW(travd::parse_daemon_config(
      "[daemon]\nsource = \"kinect\"\ngravity = \"kinect\"\n[pose]\nsource = \"none\"\n", kSource));
  // A Kinect's camera is in the file: the normals must be exact on it.
  const std::string kinect = "[daemon]\nsource = \"kinect\"\ngravity = \"kinect\"\n[pose]\nsource = \"none\"\n";
  const std::string wide = kinect + "[kinect]\nfx_px = 100\nfy_px = 100\n[normals]\nmax_depth_m = 10\n";
  CHECK_NOTHROW(travd::parse_config(wide, kSource));
  CHECK_THAT(daemon_error(wide), StartsWith(prefix(2, "daemon.source")) &&
                                     Contains("unusable with the [kinect] intrinsics") && Contains("exact integral images"));
  CHECK_NOTHROW(travd::parse_daemon_config(kinect + "[normals]\nmax_depth_m = 10\nmax_half_window_px = 16\n", kSource));
  // Everything parse_config refuses, the daemon's config refuses the same way.
  CHECK(daemon_error("[grid]\ncell_m = 9\n") == error_for("[grid]\ncell_m = 9\n"));
  // load_daemon_config names the file.
  travd::test::TempDir tmp;
  const std::string path = tmp.write("run.toml", "[daemon]\nsource = \"replay\"\n");
  CHECK_NOTHROW(travd::load_config(path));
  CHECK_THAT(input_error_message([&] { travd::load_daemon_config(path); }),
             StartsWith(path + ":2: key 'daemon.source': "));
}

TEST_CASE("rotation_from_axes builds the signed permutation", "[config]") {
  const Eigen::Matrix3d r = travd::rotation_from_axes("z,-x,-y", "k");
  // Sensor x (forward) is camera z; sensor y (left) is camera -x; sensor z (up) is camera -y.
  CHECK(r * Eigen::Vector3d::UnitX() == Eigen::Vector3d::UnitZ());
  CHECK(r * Eigen::Vector3d::UnitY() == -Eigen::Vector3d::UnitX());
  CHECK(r * Eigen::Vector3d::UnitZ() == -Eigen::Vector3d::UnitY());
  CHECK(travd::rotation_from_axes(" x, y ,z", "k") == Eigen::Matrix3d::Identity());
  CHECK_THAT(input_error_message([] { (void)travd::rotation_from_axes("x,y,w", "can.imu_axes_in_camera"); }),
             StartsWith("can.imu_axes_in_camera: "));
}
