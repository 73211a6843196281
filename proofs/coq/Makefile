# Build and check the Coq proofs: `make -C proofs/coq` (needs only coqc / coq_makefile, Coq 8.16).
# Fails on any proof error, any Admitted/admit/Axiom, or any axiom beyond Coq's standard reals.
COQMF := CoqMakefile

all: $(COQMF)
	$(MAKE) --no-print-directory -f $(COQMF)
	./check_assumptions.sh

$(COQMF): _CoqProject
	coq_makefile -f _CoqProject -o $(COQMF)

clean:
	if [ -f $(COQMF) ]; then $(MAKE) --no-print-directory -f $(COQMF) cleanall; fi
	rm -f $(COQMF) $(COQMF).conf .$(COQMF).d Assumptions*.v Assumptions*.vo Assumptions*.glob Assumptions*.vok Assumptions*.vos .Assumptions*.aux assumptions.log

.PHONY: all clean
