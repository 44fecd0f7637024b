"""Hydraulic components shared by the systems, and catalogue parts to snap a design onto."""
