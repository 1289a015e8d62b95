/// Floating-point traps for the test executables (issue #5, HARD_CASES.md "run the suite once
/// with floating-point traps on invalid operations and division by zero").
///
/// Linked into test_hard_cases and test_property, inert unless the environment asks for it:
///   ACCELBENCH_FPTRAP=1 (or "all")  trap FE_INVALID and FE_DIVBYZERO
///   ACCELBENCH_FPTRAP=invalid       trap FE_INVALID only
///   ACCELBENCH_FPTRAP=divbyzero     trap FE_DIVBYZERO only
///   ACCELBENCH_FPTRAP=survey        trap both, but report each distinct trapping instruction
///                                   once (with its test case and backtrace), count the rest,
///                                   and carry on: a map of every site in one run
///   ACCELBENCH_FPTRAP_ALLOWLIST=FILE  with survey: every site must match a line
///                                   "object | function | file | reason" of FILE (globs; see
///                                   allowed_sites.txt), else the unexpected sites are listed and
///                                   the process exits with status 3 after the run (the CTest
///                                   entries *_fptrap, label fptrap)
/// Traps are enabled when the Catch2 run starts, on the main thread; threads created later
/// (TBB workers) inherit the floating-point environment, and TBB's task contexts capture it too.
///
/// A trapping instruction raises SIGFPE. Catch2's own handler reports the test case and its
/// INFO messages (seeds, rays) and re-raises; our handler ignores that re-raise, so the
/// instruction faults again and reaches our handler with its real address, which is printed
/// as function and file:line (via addr2line) together with a backtrace. Then the process dies
/// of SIGFPE, which CTest reports as a failure.
///
/// Survey mode (x86-64 Linux only) masks the exception in the interrupted context, single-steps
/// the instruction (trap flag) so it completes with its default IEEE result, and unmasks again
/// in the SIGTRAP that follows. Catch2 would replace our SIGFPE handler during each test case,
/// so in survey mode this file interposes sigaction() and keeps ours for SIGFPE.
#define CATCH_CONFIG_EXTERNAL_INTERFACES // listener base classes, outside the main TU
#include <catch2/catch.hpp>

#include <atomic>
#include <cfenv>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dlfcn.h>
#include <execinfo.h>
#include <fnmatch.h>
#include <string>
#include <sys/wait.h>
#include <ucontext.h>
#include <unistd.h>
#include <vector>

namespace {

char g_test_name[512] = "(outside any test case)";

void write_str(const char* s) {
    ssize_t ignored = ::write(STDERR_FILENO, s, std::strlen(s));
    (void)ignored;
}

/// Print "function at file:line" for a code address, using addr2line on the object file that
/// contains it (offset relative to its load base, which is what addr2line wants for PIE).
void resolve(const void* address, bool return_address) {
    Dl_info info{};
    char line[256];
    if (!dladdr(address, &info) || !info.dli_fname) {
        std::snprintf(line, sizeof line, "    %p (unknown object)\n", address);
        write_str(line);
        return;
    }
    uintptr_t offset = uintptr_t(address) - uintptr_t(info.dli_fbase);
    if (return_address && offset) --offset; // point into the call instruction
    std::snprintf(line, sizeof line, "    %s +0x%lx: ", info.dli_fname, (unsigned long)offset);
    write_str(line);
    char hex[32];
    std::snprintf(hex, sizeof hex, "0x%lx", (unsigned long)offset);
    const pid_t pid = fork();
    if (pid == 0) {
        ::dup2(STDERR_FILENO, STDOUT_FILENO);
        execlp("addr2line", "addr2line", "-Cfip", "-e", info.dli_fname, hex, (char*)nullptr);
        write_str("(addr2line not found)\n");
        _exit(127);
    }
    if (pid > 0) {
        int status = 0;
        waitpid(pid, &status, 0);
    }
}

int g_traps = 0;       // fe* flags trapped
bool g_survey = false; // survey mode: report and carry on
std::atomic_flag g_lock = ATOMIC_FLAG_INIT;

/// Distinct trapping instructions seen in survey mode.
struct Site {
    const void* address;
    int code;
    unsigned long count;
};
constexpr int kMaxSites = 4096; // open addressing on the address; order of first sight kept
Site g_sites[kMaxSites];
int g_order[kMaxSites];
int g_site_count = 0;

/// Slot of `address` in g_sites (inserting it when new and there is room), or -1.
int find_site(const void* address, int code, bool& inserted) {
    inserted = false;
    uintptr_t h = (uintptr_t(address) * 0x9e3779b97f4a7c15ull) >> 20;
    for (int probe = 0; probe < kMaxSites; ++probe) {
        const int k = int((h + uintptr_t(probe)) % kMaxSites);
        if (g_sites[k].address == address) return k;
        if (!g_sites[k].address) {
            if (g_site_count >= kMaxSites / 2) return -1;
            g_sites[k] = {address, code, 0};
            g_order[g_site_count++] = k;
            inserted = true;
            return k;
        }
    }
    return -1;
}

const char* describe_code(int code) {
    return code == FPE_FLTINV   ? "FE_INVALID (invalid operation, e.g. 0*inf, inf-inf, 0/0)"
           : code == FPE_FLTDIV ? "FE_DIVBYZERO (division by zero)"
           : code == FPE_INTDIV ? "integer division by zero"
                                : "other floating-point exception";
}

__attribute__((noinline)) void report(const siginfo_t* si) {
    write_str("\n*** accelbench fptrap: ");
    write_str(describe_code(si->si_code));
    write_str("\n    in test case: ");
    write_str(g_test_name);
    write_str("\n    trapping instruction:\n");
    resolve(si->si_addr, false);
    write_str("    backtrace:\n");
    void* frames[24];
    const int n = backtrace(frames, 24);
    // Frames: report, on_sigfpe, the signal trampoline, the trapping instruction (printed above).
    for (int i = 4; i < n; ++i) resolve(frames[i], true);
}

// MXCSR: exception flags in bits 0-5, masks in bits 7-12 (invalid 7, divide-by-zero 9).
constexpr unsigned kMxcsrFlags = 0x3f;
unsigned mxcsr_masks() {
    return (g_traps & FE_INVALID ? 1u << 7 : 0u) | (g_traps & FE_DIVBYZERO ? 1u << 9 : 0u);
}
constexpr long kTrapFlag = 0x100; // EFLAGS.TF

void on_sigfpe(int, siginfo_t* si, void* context) {
    if (si->si_code <= 0) return; // raise()/kill() (Catch2's re-raise): the fault recurs
    if (!g_survey) {
        report(si);
        signal(SIGFPE, SIG_DFL); // die of SIGFPE on the re-executed instruction
        return;
    }
#if defined(__x86_64__) && defined(__linux__)
    while (g_lock.test_and_set(std::memory_order_acquire)) {
    }
    bool inserted = false;
    const int k = find_site(si->si_addr, si->si_code, inserted);
    if (inserted && g_site_count <= 16) report(si); // full reports for the first few only
    if (k >= 0) ++g_sites[k].count;
    g_lock.clear(std::memory_order_release);
    // Let the instruction complete masked, one single step, then unmask in on_sigtrap.
    auto* uc = static_cast<ucontext_t*>(context);
    uc->uc_mcontext.fpregs->mxcsr = (uc->uc_mcontext.fpregs->mxcsr & ~kMxcsrFlags) | mxcsr_masks();
    uc->uc_mcontext.gregs[REG_EFL] |= kTrapFlag;
#else
    report(si);
    signal(SIGFPE, SIG_DFL);
#endif
}

#if defined(__x86_64__) && defined(__linux__)
void on_sigtrap(int, siginfo_t*, void* context) {
    auto* uc = static_cast<ucontext_t*>(context);
    uc->uc_mcontext.gregs[REG_EFL] &= ~kTrapFlag;
    uc->uc_mcontext.fpregs->mxcsr &= ~(kMxcsrFlags | mxcsr_masks());
}
#endif

/// Runs addr2line on `object` at `offset` and returns its output (innermost frame first).
std::string addr2line(const char* object, unsigned long offset) {
    char hex[32];
    std::snprintf(hex, sizeof hex, "0x%lx", offset);
    int fds[2];
    if (pipe(fds) != 0) return "";
    const pid_t pid = fork();
    if (pid == 0) {
        ::dup2(fds[1], STDOUT_FILENO);
        ::close(fds[0]);
        ::close(fds[1]);
        execlp("addr2line", "addr2line", "-Cfip", "-e", object, hex, (char*)nullptr);
        _exit(127);
    }
    ::close(fds[1]);
    std::string out;
    char buf[4096];
    ssize_t got;
    while ((got = ::read(fds[0], buf, sizeof buf)) > 0) out.append(buf, size_t(got));
    ::close(fds[0]);
    if (pid > 0) {
        int status = 0;
        waitpid(pid, &status, 0);
    }
    return out;
}

/// One line of the allowlist: "object | function | file | reason", globs (fnmatch) on the
/// object's file name, the innermost function addr2line names and that function's source file
/// name ("unknown" when there is no line information).
struct AllowEntry {
    std::string object, function, file, reason;
    int line = 0;
    unsigned long hits = 0;
};

std::string trim(const std::string& s) {
    const size_t b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::string base_name(const std::string& path) {
    const size_t slash = path.rfind('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

/// Reads the allowlist; a malformed line is an error (so a typo cannot silently allow nothing).
bool read_allowlist(const char* path, std::vector<AllowEntry>& entries) {
    FILE* f = std::fopen(path, "r");
    if (!f) {
        std::fprintf(stderr, "accelbench fptrap: cannot read allowlist %s\n", path);
        return false;
    }
    char buf[2048];
    int number = 0;
    bool ok = true;
    while (std::fgets(buf, sizeof buf, f)) {
        ++number;
        const std::string line = trim(buf);
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> fields;
        size_t start = 0;
        for (int k = 0; k < 3; ++k) {
            const size_t bar = line.find('|', start);
            if (bar == std::string::npos) break;
            fields.push_back(trim(line.substr(start, bar - start)));
            start = bar + 1;
        }
        fields.push_back(trim(line.substr(start)));
        if (fields.size() != 4 || fields[0].empty() || fields[1].empty() || fields[2].empty() ||
            fields[3].empty()) {
            std::fprintf(stderr,
                         "accelbench fptrap: %s:%d: want 'object | function | file | reason'\n",
                         path, number);
            ok = false;
            continue;
        }
        entries.push_back({fields[0], fields[1], fields[2], fields[3], number, 0});
    }
    std::fclose(f);
    return ok;
}

bool g_failed_check = false; // survey found a site outside the allowlist (or a bad allowlist)

/// Runs at exit, after Catch2's main returned: a failed check overrides a zero exit status.
void exit_on_failed_check() {
    if (!g_failed_check) return;
    std::fflush(nullptr);
    _exit(3);
}

/// The survey table; with ACCELBENCH_FPTRAP_ALLOWLIST set, also the check against it: every
/// trapping site must match an entry, else the process exits non-zero after the run.
void print_survey() {
    if (!g_survey) return;
    const char* allow_path = std::getenv("ACCELBENCH_FPTRAP_ALLOWLIST");
    std::vector<AllowEntry> entries;
    const bool checking = allow_path && *allow_path;
    if (checking && !read_allowlist(allow_path, entries)) g_failed_check = true;
    std::fprintf(stderr, "\naccelbench fptrap survey: %d distinct trapping instruction(s)\n",
                 g_site_count);
    std::vector<std::string> unexpected;
    for (int n = 0; n < g_site_count; ++n) {
        const Site& site = g_sites[g_order[n]];
        Dl_info info{};
        std::string object = "unknown", function = "??", file = "unknown", where;
        unsigned long offset = 0;
        if (dladdr(site.address, &info) && info.dli_fname) {
            object = info.dli_fname;
            offset = (unsigned long)(uintptr_t(site.address) - uintptr_t(info.dli_fbase));
            where = addr2line(info.dli_fname, offset);
            const std::string first = where.substr(0, where.find('\n'));
            const size_t at = first.rfind(" at ");
            function = trim(at == std::string::npos ? first : first.substr(0, at));
            if (at != std::string::npos) {
                const std::string loc = first.substr(at + 4);
                const std::string path = loc.substr(0, loc.rfind(':'));
                if (path != "??" && !path.empty()) file = base_name(path);
            }
        }
        const std::string object_name = base_name(object);
        const AllowEntry* match = nullptr;
        for (AllowEntry& e : entries) {
            if (fnmatch(e.object.c_str(), object_name.c_str(), 0) == 0 &&
                fnmatch(e.function.c_str(), function.c_str(), 0) == 0 &&
                fnmatch(e.file.c_str(), file.c_str(), 0) == 0) {
                e.hits += site.count;
                match = &e;
                break;
            }
        }
        std::fprintf(stderr, "  %8lu x %s%s\n    %s +0x%lx: %s", site.count,
                     describe_code(site.code),
                     !checking ? ""
                     : match   ? " [allowed]"
                               : " [UNEXPECTED]",
                     object.c_str(), offset, where.empty() ? "??\n" : where.c_str());
        if (checking && !match) {
            char line[64];
            std::snprintf(line, sizeof line, " +0x%lx ", offset);
            unexpected.push_back(object_name + line + function + " (" + file + ")  " +
                                 describe_code(site.code));
        }
    }
    if (!checking) return;
    for (const AllowEntry& e : entries)
        if (!e.hits)
            std::fprintf(
                stderr, "accelbench fptrap: allowlist line %d matched nothing here: %s | %s | %s\n",
                e.line, e.object.c_str(), e.function.c_str(), e.file.c_str());
    if (!unexpected.empty()) {
        g_failed_check = true;
        std::fprintf(stderr,
                     "\naccelbench fptrap: %zu unexpected trapping site(s), not in %s "
                     "(fix the code, or add 'object | function | file | reason'):\n",
                     unexpected.size(), allow_path);
        for (const std::string& u : unexpected) std::fprintf(stderr, "  %s\n", u.c_str());
    } else if (!g_failed_check) {
        std::fprintf(stderr, "accelbench fptrap: all %d trapping site(s) are in %s\n", g_site_count,
                     allow_path);
    }
    if (g_failed_check) std::atexit(exit_on_failed_check);
}

using SigactionFn = int (*)(int, const struct sigaction*, struct sigaction*);
SigactionFn real_sigaction() {
    static const auto fn = reinterpret_cast<SigactionFn>(dlsym(RTLD_NEXT, "sigaction"));
    return fn;
}

int requested_traps() {
    const char* s = std::getenv("ACCELBENCH_FPTRAP");
    if (!s || !*s || std::strcmp(s, "0") == 0) return 0;
    if (std::strcmp(s, "invalid") == 0) return FE_INVALID;
    if (std::strcmp(s, "divbyzero") == 0) return FE_DIVBYZERO;
    return FE_INVALID | FE_DIVBYZERO;
}

/// Enables the traps when the run starts and remembers the current test case for the report.
class FpTrapListener : public Catch::TestEventListenerBase {
public:
    using TestEventListenerBase::TestEventListenerBase;

    void testRunStarting(const Catch::TestRunInfo& info) override {
        TestEventListenerBase::testRunStarting(info);
        const int traps = requested_traps();
        if (!traps) return;
        g_traps = traps;
        const char* mode = std::getenv("ACCELBENCH_FPTRAP");
        g_survey = std::strcmp(mode, "survey") == 0;
        struct sigaction sa {};
        sa.sa_sigaction = on_sigfpe;
        sa.sa_flags = SA_SIGINFO;
        sigemptyset(&sa.sa_mask);
        real_sigaction()(SIGFPE, &sa, nullptr);
#if defined(__x86_64__) && defined(__linux__)
        if (g_survey) {
            sa.sa_sigaction = on_sigtrap;
            real_sigaction()(SIGTRAP, &sa, nullptr);
        }
#endif
        void* warm[2];
        backtrace(warm, 2); // loads the unwinder now rather than inside the handler
        std::feclearexcept(FE_ALL_EXCEPT);
        feenableexcept(traps);
        std::fprintf(stderr, "accelbench fptrap: trapping%s%s (ACCELBENCH_FPTRAP=%s)\n",
                     traps & FE_INVALID ? " FE_INVALID" : "",
                     traps & FE_DIVBYZERO ? " FE_DIVBYZERO" : "", std::getenv("ACCELBENCH_FPTRAP"));
    }

    void testRunEnded(const Catch::TestRunStats& stats) override {
        TestEventListenerBase::testRunEnded(stats);
        if (g_traps) fedisableexcept(g_traps); // this thread's own reporting needs no traps
        print_survey();
    }

    void testCaseStarting(const Catch::TestCaseInfo& info) override {
        TestEventListenerBase::testCaseStarting(info);
        std::snprintf(g_test_name, sizeof g_test_name, "%s", info.name.c_str());
    }
};

} // namespace

CATCH_REGISTER_LISTENER(FpTrapListener)

/// Survey mode only: keep our SIGFPE handler when Catch2 installs its own around each test case
/// (it would report the first trap as a fatal error). Everything else goes to libc.
extern "C" int sigaction(int sig, const struct sigaction* act, struct sigaction* old) noexcept {
    if (g_survey && sig == SIGFPE && act) return real_sigaction()(sig, nullptr, old);
    return real_sigaction()(sig, act, old);
}
