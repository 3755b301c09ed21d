"""The paper checked: its printed equations against the derivations, written to derivations/."""
