"""The paper's simulation study (Section III): Table I scenarios, Table II metrics, Figs. 2-5."""
