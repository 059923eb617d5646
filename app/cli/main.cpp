// pednav-cli: the headless PedNav tool (docs/cli.md).
#include <cstring>
#include <exception>
#include <iostream>
#include <new>

#include "cli_common.hpp"

namespace {

const char* kUsageText =
    "usage: pednav-cli COMMAND [ARGS]\n"
    "commands:\n"
    "  info FILE|FOLDER [--format F] [--mapping FILE] [--max-gap S]\n"
    "      print one JSON object describing the recording\n"
    "  convert IN OUT [--format F] [--mapping FILE]\n"
    "      write any importable input as a native PedNav recording\n"
    "  simulate SCENARIO --seed N --out DIR [--rate HZ] [--lean F[,G]] [--smoothing S]\n"
    "      generate a walk with exact ground truth; scenarios: parking-loop,\n"
    "      calibration-circle, lateral, backward, mixed, stand-still; --lean: how far\n"
    "      the trunk pitches into its frontal acceleration (0-1; G: while slowing down,\n"
    "      default F; default 0.84,0.61 as measured on IPOL's walkers; 0: upright)\n"
    "      --smoothing: half-width of the speed's smoothing (s, default 0: none)\n"
    "  calibrate INPUT --model M --out PROFILE.json [--format F] [--mapping FILE] [--force]\n"
    "          [--known-length M] [--height M] [--levelling auto|walk|each-sample]\n"
    "          [--gravity-lowpass HZ] [--each-sample-lowpass HZ]\n"
    "      compass/gyro calibration profile; M: ellipse2d ellipse2d-rotated ellipsoid\n"
    "      (a bad verdict exits 0: it is in the file and on stderr)\n"
    "  process INPUT --out DIR [--format F] [--mapping FILE] [--config FILE]\n"
    "          [--mounting auto|+x|-x|+y|-y|+z|-z] [--fusion exponential|kalman]\n"
    "          [--track-rate HZ] [--declination DEG] [--calibration PROFILE.json]\n"
    "      steps, heading, trajectories: DIR/steps.csv, DIR/track.csv, DIR/summary.json\n"
    "  emulate FILE --protocol P (--pty | --port DEV) [--speed X] [--baud B]\n"
    "          [--faults SPEC] [--duration S] [--link PATH] [--wait-reader S]\n"
    "      stream a recording as a live unit; first stdout line: the device path\n"
    "  record --port DEV --protocol P --out FILE [--duration S] [--baud B]\n"
    "      record a live stream to a native recording; link counters as JSON\n"
    "protocols: pns-ascii raw csv (--mapping FILE) cobs (docs/protocol.md)\n"
    "formats: auto pednav oxford-folder oxford-validation xsens getsensordata generic-csv\n"
    "  sunsided-folder (docs/formats.md)\n"
    "exit status: 0 success, 1 usage error, 2 bad input (message on stderr)\n";

}  // namespace

int main(int argc, char** argv) {
    using namespace pednav::cli;
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
        std::strcmp(argv[1], "help") == 0) {
        std::cout << kUsageText;
        return argc < 2 ? kUsage : kOk;
    }
    const std::string cmd = argv[1];
    try {
        if (cmd == "info") return cmdInfo(argc, argv);
        if (cmd == "convert") return cmdConvert(argc, argv);
        if (cmd == "simulate") return cmdSimulate(argc, argv);
        if (cmd == "process") return cmdProcess(argc, argv);
        if (cmd == "calibrate") return cmdCalibrate(argc, argv);
        if (cmd == "emulate") return cmdEmulate(argc, argv);
        if (cmd == "record") return cmdRecord(argc, argv);
        std::cerr << "pednav-cli: unknown command '" << cmd << "'\n" << kUsageText;
        return kUsage;
    } catch (const UsageError& e) {
        std::cerr << "pednav-cli " << cmd << ": " << e.what() << "\n";
        return kUsage;
    } catch (const pednav::InputError& e) {
        std::cerr << "pednav-cli " << cmd << ": " << e.what() << "\n";
        return kBadInput;
    } catch (const std::bad_alloc&) {
        std::cerr << "pednav-cli " << cmd << ": out of memory (input too large for this machine)\n";
        return kBadInput;
    } catch (const std::exception& e) {
        std::cerr << "pednav-cli " << cmd << ": " << e.what() << "\n";
        return kBadInput;
    } catch (...) {
        std::cerr << "pednav-cli " << cmd << ": unexpected error\n";
        return kBadInput;
    }
}
