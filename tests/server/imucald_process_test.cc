// The imucald and imucal binaries as an operator and a lab use them: keys made on
// the command line, `imucald serve` in its own process, `imucal upload`, SIGTERM.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "http/http.h"
#include "tests/file_helpers.h"
#include "tests/server/raw_connection.h"

namespace imucal {
namespace {

namespace fs = std::filesystem;
using imucal::testing::Slurp;
using imucal::testing::UnusedPort;

struct Output {
  int exit_code;
  std::string out, err;
};

class ImucaldProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("imucal_process_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = (dir_ / "imucal.db").string();
  }
  void TearDown() override {
    if (server_ > 0) {
      ::kill(server_, SIGKILL);
      ::waitpid(server_, nullptr, 0);
    }
    fs::remove_all(dir_);
  }

  Output Run(const std::string& command) {
    const std::string cmd = command + " >" + (dir_ / "out").string() + " 2>" +
                            (dir_ / "err").string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp((dir_ / "out").string()),
            Slurp((dir_ / "err").string())};
  }

  // Starts `imucald serve` on a free port (or `listen`) and waits until it says
  // where it listens.
  void StartServer(const std::string& listen = "127.0.0.1:0",
                   const std::string& max_upload_mb = "64") {
    const std::string log = (dir_ / "server.log").string();
    fs::remove(log);  // a port left by an earlier start must not be read
    server_ = ::fork();
    ASSERT_GE(server_, 0);
    if (server_ == 0) {
      std::freopen(log.c_str(), "w", stderr);
      ::execl(IMUCALD, IMUCALD, "serve", "--db", db_.c_str(), "--listen", listen.c_str(),
              "--max-upload-mb", max_upload_mb.c_str(), static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    const std::regex serving("\"address\":\"http://127\\.0\\.0\\.1:([0-9]+)\"");
    for (int i = 0; i < 400; ++i) {
      std::smatch m;
      const std::string text = Slurp(log);
      if (std::regex_search(text, m, serving)) {
        port_ = std::stoi(m[1]);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "imucald did not start: " << Slurp(log);
  }

  // Starts `imucald serve` on a free port with its stderr a pipe, whose read end
  // goes to *read_end, as a shell would (SIGPIPE at its default: this process
  // ignores it), and waits until it answers.
  void StartServerLoggingToPipe(int* read_end) {
    int log_pipe[2];
    ASSERT_EQ(::pipe(log_pipe), 0);
    port_ = UnusedPort();
    const std::string listen = "127.0.0.1:" + std::to_string(port_);
    server_ = ::fork();
    ASSERT_GE(server_, 0);
    if (server_ == 0) {
      ::signal(SIGPIPE, SIG_DFL);
      ::dup2(log_pipe[1], STDERR_FILENO);
      ::close(log_pipe[0]);
      ::close(log_pipe[1]);
      ::execl(IMUCALD, IMUCALD, "serve", "--db", db_.c_str(), "--listen", listen.c_str(),
              static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    ::close(log_pipe[1]);
    *read_end = log_pipe[0];
    httplib::Client client("127.0.0.1", port_);
    for (int i = 0; i < 500; ++i) {
      if (client.Get("/livez")) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "imucald did not answer /livez";
  }

  // Sends SIGTERM and returns the exit code, or -1 when the server has not exited
  // within `bound` (then it is killed): a hang detector, not a measure (bench/load.sh
  // measures how long a stop takes).
  int StopServer(std::chrono::seconds bound = std::chrono::seconds(5)) {
    ::kill(server_, SIGTERM);
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + bound;
    while (::waitpid(server_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) return -1;  // TearDown kills it
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    server_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string Url() const { return "http://127.0.0.1:" + std::to_string(port_); }

  fs::path dir_;
  std::string db_;
  pid_t server_ = -1;
  int port_ = 0;
};

// What the server said reaches the one who ran `imucal upload`: the 413 of a body
// over --max-upload-mb (sent whole before the client reads, as the server reads
// and drops it), and the warnings of a run it stored.
TEST_F(ImucaldProcessTest, UploadShowsTheServersRefusalAndWarnings) {
  const Output key = Run(std::string(IMUCALD) + " keys add --db " + db_ + " --scope write");
  ASSERT_EQ(key.exit_code, 0) << key.err;
  const std::string token = key.out.substr(0, key.out.find('\n'));
  for (const char* seconds : {"60", "5"}) {
    ASSERT_EQ(Run(std::string(IMUCAL) + " simulate --out " + (dir_ / seconds).string() +
                  " --seed 3 --seconds " + seconds).exit_code, 0);
  }
  StartServer("127.0.0.1:0", "1");
  const std::string upload = "IMUCAL_KEY=" + token + " " + IMUCAL + " upload --server " + Url() + " ";
  const Output large = Run(upload + (dir_ / "60").string() + "/MT_*.txt");
  EXPECT_EQ(large.exit_code, 1) << "not a signal's exit code: " << large.err;
  EXPECT_NE(large.err.find("the server answered 413: the request body (Content-Length "),
            std::string::npos)
      << large.err;
  EXPECT_NE(large.err.find("larger than the limit of 1 MB (imucald --max-upload-mb)"),
            std::string::npos)
      << large.err;

  const Output small = Run(upload + (dir_ / "5").string() + "/MT_*.txt");
  ASSERT_EQ(small.exit_code, 0) << small.err;
  EXPECT_NE(small.out.find("stored run 1"), std::string::npos) << small.out;
  EXPECT_NE(small.err.find("imucal upload: warning: latitude_deg was not given"), std::string::npos)
      << small.err;
}

TEST_F(ImucaldProcessTest, KeysServeUploadRevokeBackupStopAndRestore) {
  const Output key = Run(std::string(IMUCALD) + " keys add --db " + db_ + " --scope write --name rig1");
  ASSERT_EQ(key.exit_code, 0) << key.err;
  const std::string token = key.out.substr(0, key.out.find('\n'));
  ASSERT_EQ(token.rfind("imk_", 0), 0u) << key.out;
  const Output list = Run(std::string(IMUCALD) + " keys list --db " + db_);
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find("write"), std::string::npos);
  EXPECT_NE(list.out.find("rig1"), std::string::npos);
  EXPECT_EQ(list.out.find(token.substr(17)), std::string::npos) << "a secret was listed";

  ASSERT_EQ(Run(std::string(IMUCAL) + " simulate --out " + (dir_ / "run").string() +
                " --seed 3 --seconds 20").exit_code, 0);
  StartServer();
  const std::string files = (dir_ / "run").string() + "/MT_*.txt";
  const std::string upload = std::string(IMUCAL) + " upload --server " + Url() +
                             " --recorded-at 2024-03-14T10:00:00Z ";
  const Output first = Run("IMUCAL_KEY=" + token + " " + upload + files);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.out.find("stored run 1 of device SIM00001"), std::string::npos) << first.out;
  const Output again = Run(upload + "--key " + token + " " + files);
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("already stored run 1"), std::string::npos) << again.out;

  httplib::Client client("127.0.0.1", port_);
  httplib::Result run = client.Get("/v1/devices/SIM00001/runs/1",
                                   {{"Authorization", "Bearer " + token}});
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, 200);
  EXPECT_EQ(nlohmann::json::parse(run->body)["recorded_at"], "2024-03-14T10:00:00Z");

  const std::string key_id = token.substr(4, 12);
  ASSERT_EQ(Run(std::string(IMUCALD) + " keys revoke --db " + db_ + " " + key_id).exit_code, 0);
  const Output revoked = Run(upload + "--key " + token + " --mode seed " + files);
  EXPECT_EQ(revoked.exit_code, 1);
  EXPECT_NE(revoked.err.find("the server answered 401: the API key is not valid"),
            std::string::npos)
      << revoked.err;

  // A backup taken while the server runs holds the run; restoring it is copying it
  // over the database of a stopped server.
  const std::string backup = (dir_ / "backup.db").string();
  const Output b = Run(std::string(IMUCALD) + " backup --db " + db_ + " " + backup);
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(Run(std::string(IMUCALD) + " backup --db " + db_ + " " + backup).exit_code, 1)
      << "a backup must not overwrite";

  EXPECT_EQ(StopServer(), 0);

  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db_ + suffix);
  fs::copy_file(backup, db_);
  StartServer();
  httplib::Client restored("127.0.0.1", port_);
  // The key was revoked before the backup: check with a new one.
  const Output reader = Run(std::string(IMUCALD) + " keys add --db " + db_ + " --scope read");
  ASSERT_EQ(reader.exit_code, 0) << reader.err;
  httplib::Result after = restored.Get(
      "/v1/devices/SIM00001/runs/1",
      {{"Authorization", "Bearer " + reader.out.substr(0, reader.out.find('\n'))}});
  ASSERT_TRUE(after);
  EXPECT_EQ(after->status, 200);
  EXPECT_EQ(nlohmann::json::parse(after->body)["recorded_at"], "2024-03-14T10:00:00Z");
}

TEST_F(ImucaldProcessTest, ASecondServerOnAPortInUseExitsAndSaysSo) {
  StartServer();
  const Output second = Run(std::string(IMUCALD) + " serve --db " + (dir_ / "other.db").string() +
                            " --listen 127.0.0.1:" + std::to_string(port_));
  EXPECT_EQ(second.exit_code, 1);
  EXPECT_NE(second.err.find("address already in use"), std::string::npos) << second.err;
  EXPECT_EQ(StopServer(), 0);
}

TEST_F(ImucaldProcessTest, SigtermStopsTheServerWhileClientsHoldHeadsOpen) {
  StartServer();
  std::vector<std::unique_ptr<testing::RawConnection>> held;
  for (const char* bytes : {"GET /livez HTTP/1.1\r\nHost: x\n\n", "GET /livez HTTP/1.1\r\nHo",
                            "GET /livez HTTP/1.1\r\nHost: x\r\nX-A: 1\nX-B: 2\n",
                            "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nContent-Length: 99\r\n\r\n{"}) {
    held.push_back(std::make_unique<testing::RawConnection>(port_));
    ASSERT_TRUE(held.back()->Send(bytes));
  }
  EXPECT_EQ(StopServer(), 0);
}

TEST_F(ImucaldProcessTest, EveryLineTheServerWritesIsAJsonObject) {
  StartServer();
  httplib::Client client("127.0.0.1", port_);
  ASSERT_TRUE(client.Get("/livez"));
  ASSERT_TRUE(client.Get("/v1/devices"));
  testing::RawConnection refused(port_);
  ASSERT_TRUE(refused.Send("GET / HTTP/1.1\n\n"));
  refused.ReadToClose(std::chrono::seconds(2));
  ASSERT_EQ(StopServer(), 0);
  std::istringstream log(Slurp((dir_ / "server.log").string()));
  int lines = 0;
  std::set<std::string> messages;
  for (std::string line; std::getline(log, line); ++lines) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    ASSERT_TRUE(j.is_object()) << "not a JSON object: " << line;
    ASSERT_TRUE(j.contains("time")) << line;
    if (j.contains("message")) messages.insert(j["message"]);
  }
  EXPECT_EQ(lines, 6);  // serving, three requests, stopping, stopped
  EXPECT_EQ(messages, (std::set<std::string>{"serving", "stopping", "stopped"}));
}

// A log consumer that stops reading: stderr is a pipe nobody reads for a while.
// Requests are still answered, the lines that did not fit are counted and later
// said, and SIGTERM stops the server while the pipe is full again.
TEST_F(ImucaldProcessTest, AStderrNobodyReadsHoldsNoRequestAndNoStop) {
  int log_pipe = -1;
  ASSERT_NO_FATAL_FAILURE(StartServerLoggingToPipe(&log_pipe));
  httplib::Client client("127.0.0.1", port_);
  client.set_read_timeout(5, 0);
  // Each 404 of a long path makes an access-log line of about 8 KB: 2,500 are more
  // than the pipe (64 KB) and the writer's queue (16 MB) hold.
  const std::string path = "/" + std::string(8000, 'x');
  const auto fill = [&] {
    for (int i = 0; i < 2500; ++i) {
      httplib::Result r = client.Get(path);
      ASSERT_TRUE(r) << "request " << i << " was not answered";
      ASSERT_EQ(r->status, 404);
    }
  };
  ASSERT_NO_FATAL_FAILURE(fill());
  httplib::Result metrics = client.Get("/metrics");
  ASSERT_TRUE(metrics);
  const std::regex dropped_metric("\nimucal_log_lines_dropped_total ([0-9]+)\n");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(metrics->body, m, dropped_metric)) << metrics->body;
  EXPECT_GT(std::stoi(m[1]), 0);
  // Once the pipe is read again, a warning says how many lines were lost.
  std::string log;
  char buffer[1 << 16];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (log.find("log lines dropped") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    pollfd p{log_pipe, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = ::read(log_pipe, buffer, sizeof buffer);
    if (n <= 0) break;
    log.append(buffer, static_cast<std::size_t>(n));
  }
  EXPECT_NE(log.find("\"message\":\"log lines dropped: stderr was not read fast enough\""),
            std::string::npos);
  // Full again, and nobody reads: the stop is not held.
  ASSERT_NO_FATAL_FAILURE(fill());
  EXPECT_EQ(StopServer(std::chrono::seconds(10)), 0);
  ::close(log_pipe);
}

// A log reader that goes away (its end of the pipe closed) ends nothing: the
// writes to stderr fail and their lines are dropped, the requests are answered.
TEST_F(ImucaldProcessTest, AStderrWhoseReaderLeftEndsNothing) {
  int log_pipe = -1;
  ASSERT_NO_FATAL_FAILURE(StartServerLoggingToPipe(&log_pipe));
  httplib::Client client("127.0.0.1", port_);
  client.set_read_timeout(5, 0);
  ::close(log_pipe);
  for (int i = 0; i < 50; ++i) {
    httplib::Result r = client.Get("/livez");
    ASSERT_TRUE(r) << "request " << i << " was not answered";
    EXPECT_EQ(r->status, 200);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // each line written on its own
  }
  EXPECT_EQ(StopServer(), 0);
}

TEST_F(ImucaldProcessTest, AnUploadNobodyTookIsSentAgainUntilItIsStored) {
  const Output key = Run(std::string(IMUCALD) + " keys add --db " + db_ + " --scope write");
  ASSERT_EQ(key.exit_code, 0) << key.err;
  const std::string token = key.out.substr(0, key.out.find('\n'));
  ASSERT_EQ(Run(std::string(IMUCAL) + " simulate --out " + (dir_ / "run").string() +
                " --seed 4 --seconds 10").exit_code, 0);
  const std::string listen = "127.0.0.1:" + std::to_string(UnusedPort());
  const std::string upload = std::string(IMUCAL) + " upload --server http://" + listen +
                             " --key " + token + " " + (dir_ / "run").string() + "/MT_*.txt";
  const Output refused = Run(upload + " --retries 0");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("nothing answers there"), std::string::npos) << refused.err;
  EXPECT_EQ(refused.err.find("again in"), std::string::npos) << refused.err;

  // Attempts at 0, 1 and 3 s; the server listens from about 1.5 s.
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    StartServer(listen);
  });
  const Output retried = Run(upload + " --retries 2");
  late.join();
  EXPECT_EQ(retried.exit_code, 0) << retried.err;
  EXPECT_NE(retried.err.find("nothing answers there (is imucald running, on that address and "
                             "port?); again in 1 s"),
            std::string::npos)
      << retried.err;
  EXPECT_NE(retried.out.find("stored run 1 of device SIM00001"), std::string::npos) << retried.out;
}

TEST_F(ImucaldProcessTest, UsageErrorsExitWithTwoAndSayWhy) {
  const struct {
    std::string command;
    const char* expected;
  } cases[] = {
      {std::string(IMUCALD) + " serve --listen nowhere", "--listen: 'nowhere' must be HOST:PORT"},
      {std::string(IMUCALD) + " keys add --db " + db_ + " --scope root",
       "scope 'root' is not one of read, write, admin"},
      {std::string(IMUCALD) + " frobnicate", "unknown command 'frobnicate'"},
      {std::string(IMUCAL) + " upload --server 127.0.0.1:1 --key k a.txt",
       "--server must be a URL such as http://127.0.0.1:8080"},
      {std::string(IMUCAL) + " upload --server http://127.0.0.1:1 --key k --retries -1 a.txt",
       "--retries must be a whole number from 0 to 100"},
  };
  for (const auto& c : cases) {
    const Output o = Run(c.command);
    EXPECT_EQ(o.exit_code, 2) << c.command;
    EXPECT_NE(o.err.find(c.expected), std::string::npos) << c.command << "\n" << o.err;
  }
}

}  // namespace
}  // namespace imucal
