// tbv-report: the demo's contact sheet and HTML report (pipeline/corpus/corpus_report.h).
#include "corpus/corpus_report.h"

int main(int argc, char** argv) {
  return tbv::run_report_main(argc, argv);
}
