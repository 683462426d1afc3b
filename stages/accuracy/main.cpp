// tbv-accuracy: orthoimage accuracy against simulated ground truth (pipeline/accuracy/ortho_accuracy.h).
#include "accuracy/ortho_accuracy.h"

int main(int argc, char** argv) {
  return tbv::run_accuracy_main(argc, argv);
}
