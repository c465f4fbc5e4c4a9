"""Scripted or learned experts that produce each task's demonstrations."""
