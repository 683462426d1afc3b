tbv_add_stage(report LIBS tbv_corpus_report)
