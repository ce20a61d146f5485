"""Muscle physiology beyond ideal force generators: Hill-type muscles
(:mod:`~hipocp.muscles.hill`, curves in :mod:`~hipocp.muscles.curves`) and EMG processing and
tracking (:mod:`~hipocp.muscles.emg`)."""
