"""The paper's experiment (§6): cases, resumable parallel runs, Table 2 and Fig. 6."""
